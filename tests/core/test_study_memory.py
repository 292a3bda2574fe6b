"""The per-run peak-memory measure: it sees an allocation of known size, and resets."""

import numpy as np
import pytest

from blastfsi.core.memory import peak_rss_mib, reset_peak_rss

SIZE_MIB = 200  # an allocation well above the noise of the interpreter's own RSS changes


def test_peak_rss_sees_a_known_allocation_and_resets():
    if not reset_peak_rss():
        pytest.skip("this OS cannot reset the peak RSS (/proc/self/clear_refs)")
    before = peak_rss_mib()
    block = np.ones(SIZE_MIB * 2**20 // 8)  # float64: 8 bytes each, every page touched
    peak = peak_rss_mib()
    assert SIZE_MIB * 0.98 <= peak - before <= SIZE_MIB * 1.1  # the block, plus a little
    del block
    reset_peak_rss()
    assert peak_rss_mib() <= peak - SIZE_MIB * 0.9  # the freed block left the peak
