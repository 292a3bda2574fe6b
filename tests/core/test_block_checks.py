"""``check_finite``'s loop against its numpy twin, and the error it raises at the first bad
point (a body's check at every step)."""

import numpy as np
import pytest

from blastfsi.core.blocks import Block, _first_nonfinite_kernel, check_finite, first_nonfinite_row
from blastfsi.core.errors import InstabilityError


@pytest.mark.parametrize("seed", range(8))
def test_first_nonfinite_row_equals_the_numpy_twin(seed):
    rng = np.random.default_rng(seed)
    n, k = int(rng.integers(1, 60)), int(rng.integers(1, 4))
    arr = rng.normal(size=(n, k))
    for _ in range(int(rng.integers(0, 4))):       # 0–3 bad entries: NaN, +inf, −inf
        arr[rng.integers(0, n), rng.integers(0, k)] = rng.choice([np.nan, np.inf, -np.inf])
    assert _first_nonfinite_kernel()(arr) == first_nonfinite_row(arr)


def test_check_finite_names_the_first_bad_point_and_quantity():
    block = Block(name="bar", order=2, q=[np.zeros((5, 2)) for _ in range(3)])
    x = np.arange(10.0).reshape(5, 2)
    check_finite(block, "PD body 'bar'", x, 3, 1e-6, 1e-7, 2e-7)        # all finite: silent
    block.q[1][4, 0] = np.inf
    block.q[1][2, 1] = np.nan
    with pytest.raises(InstabilityError, match="non-finite velocity in PD body 'bar'") as err:
        check_finite(block, "PD body 'bar'", x, 3, 1e-6, 1e-7, 2e-7)
    assert "point 2 at X = [4. 5.]" in str(err.value)
    block.q[0][3, 0] = -np.inf                                          # displacement first
    with pytest.raises(InstabilityError, match="non-finite displacement") as err:
        check_finite(block, "PD body 'bar'", x, 3, 1e-6, 1e-7, 2e-7)
    assert "point 3" in str(err.value)
