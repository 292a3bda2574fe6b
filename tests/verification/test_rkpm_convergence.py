"""Slow RKPM verification: cantilever convergence to 32 node rows and the P-wave at two
resolutions (python -m pytest -m slow tests/verification/test_rkpm_convergence.py).

The study code is ``benchmarks/rkpm_verification.py`` (it also writes the docs tables); the
exact cantilever solution there is checked symbolically in
``tests/plugins/rkpm_solid/test_rkpm_cantilever.py``.
"""

import pathlib
import sys

import numpy as np
import pytest

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[2] / "benchmarks"))
import rkpm_verification as rv  # noqa: E402


@pytest.mark.slow
@pytest.mark.parametrize("integration", ["scni", "scni_subcells"])
def test_cantilever_rates_to_32_rows(integration):
    errs = [rv.cantilever(n, integration)[:3] for n in (8, 16, 32)]
    l2 = np.array([e[0] for e in errs])
    en = np.array([e[1] for e in errs])
    rates_l2 = np.log2(l2[:-1] / l2[1:])
    rates_en = np.log2(en[:-1] / en[1:])
    # linear basis: O(h²) displacement, O(h) energy (docs/verification/rkpm.md table)
    assert np.all(rates_l2 > 1.7), (rates_l2, l2)
    assert np.all(rates_en > 0.9), (rates_en, en)
    assert l2[-1] < 2e-3


@pytest.mark.slow
def test_wave_speed_converges():
    d1 = abs(rv.bar_run(0.01, "scni_subcells")[0])
    d2 = abs(rv.bar_run(0.005, "scni_subcells")[0])
    assert d2 < d1 < 0.02
