"""Make the package and the test helpers importable when the tests run from a source checkout
(``--import-mode=importlib`` puts neither on ``sys.path``); an installed package wins."""

import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
for folder in (HERE, HERE.parent):
    if str(folder) not in sys.path:
        sys.path.append(str(folder))
