"""Test-wide settings.

Hypothesis draws new examples on every local run, which is how it finds new failures; under CI
(``CI`` set, as ``.ci/run`` is run) it is derandomized, so whether a submission lands does not
depend on the draw. An example it finds goes into the test as an ``@example``.
"""

import os

from hypothesis import settings

settings.register_profile("ci", derandomize=True)
if os.environ.get("CI"):
    settings.load_profile("ci")
