"""Slow: P-wave speed of the PD solid under refinement (three levels), rate and bound."""

import numpy as np
import pytest

pytestmark = pytest.mark.slow


def test_pd_wave_speed_converges():
    import importlib.util
    from pathlib import Path

    path = Path(__file__).resolve().parents[2] / "benchmarks" / "pd_verification.py"
    spec = importlib.util.spec_from_file_location("pd_verification", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    hs = [2e-3, 1e-3, 0.5e-3]      # pulse width 8 mm: 4, 8, 16 spacings
    errs = [abs(mod.wave_error(h)) for h in hs]
    # acceptance bound at the default δ from 8 spacings per pulse width on (task: 2 %)
    assert max(errs[1:]) <= 0.02, errs
    rate = np.log(errs[0] / errs[1]) / np.log(2)
    print(f"wave-speed errors {errs}, observed rate {rate:.2f} between h = 2 and 1 mm")
    # dispersion of a second-order scheme: at least first order observed, error keeps falling
    assert rate >= 1.0 and errs[2] <= errs[0], (errs, rate)
