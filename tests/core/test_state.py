"""core/state.py: a checkpoint state is checked whole (keys, shapes, dtypes) before anything is
written, and what an HDF5 checkpoint gives back passes the same checks."""

import numpy as np
import pytest

from blastfsi.core.blocks import Block
from blastfsi.core.errors import CheckpointError
from blastfsi.core.outputs import read_checkpoint, write_checkpoint
from blastfsi.core.state import load_state_into, prefixed


def _parts():
    # a block of 3 nodes × 2 components and two arrays of other kinds (values arbitrary)
    block = Block.zeros("body:x", 2, 3, 2)
    return block, np.zeros(4), np.zeros(3, dtype=bool)


def _arrays(block, damage, free):
    return {**block.state_arrays(), "damage": damage, "free": free}


def _state():
    rng = np.random.default_rng(0)
    return {"q0": rng.normal(size=(3, 2)), "q1": rng.normal(size=(3, 2)),
            "q2": rng.normal(size=(3, 2)), "damage": rng.random(4),
            "free": np.array([True, False, True]), "work": 2.5}


def test_a_matching_state_loads_in_place_and_returns_the_scalars():
    block, damage, free = _parts()
    q0 = block.q[0]
    state = _state()
    scalars = load_state_into(state, _arrays(block, damage, free), "body 'x'", scalars=("work",))
    assert scalars == {"work": 2.5} and block.q[0] is q0
    for key, arr in _arrays(block, damage, free).items():
        assert np.array_equal(arr, state[key]), key


@pytest.mark.parametrize(("change", "words"), [
    (lambda s: s.pop("damage"), ["'damage'", "lacks", "shape (4,), dtype float64"]),
    (lambda s: s.update(damage=np.zeros(5)), ["'damage'", "shape (5,)", "expected (4,)"]),
    (lambda s: s.update(free=np.zeros(3)), ["'free'", "dtype float64", "expected bool"]),
    (lambda s: s.update(work=np.zeros(2)), ["'work'", "shape (2,)", "expected ()"]),
    (lambda s: s.update(extra=np.zeros(1)), ["'extra'", "does not keep"]),
])
def test_a_wrong_state_names_the_key_and_writes_nothing(change, words):
    block, damage, free = _parts()
    state = _state()
    change(state)
    with pytest.raises(CheckpointError) as err:
        load_state_into(state, _arrays(block, damage, free), "body 'x'", scalars=("work",))
    for word in words:
        assert word in str(err.value), str(err.value)
    assert "body 'x'" in str(err.value)
    # q0 comes first and matched: still untouched, the check runs before any copy
    assert not block.q[0].any() and not damage.any()


def test_an_hdf5_checkpoint_gives_back_what_the_checks_expect(tmp_path):
    # h5py returns a bool dataset as bool and a float as a 0-d float64: both must pass
    block, damage, free = _parts()
    state = _state()
    history = {"eqps": np.linspace(0.0, 1.0, 4)}
    path = write_checkpoint(tmp_path / "c.h5", {**state, **prefixed("history", history)}, 1,
                            0.0, "{}")
    back, *_ = read_checkpoint(path)
    loaded = {"eqps": np.zeros(4)}
    load_state_into(back, {**_arrays(block, damage, free), **prefixed("history", loaded)},
                    "body 'x'", scalars=("work",))
    assert np.array_equal(free, state["free"]) and np.array_equal(loaded["eqps"], history["eqps"])


def test_block_state_keys_and_levels():
    block = Block.zeros("fluid", 1, 2, 4)
    assert list(block.state_arrays(("Y", "Ydot"))) == ["Y", "Ydot"]
    with pytest.raises(ValueError, match="2 arrays"):
        block.state_arrays(("Y",))
    block.q[0][...] = 3.0
    block.reset_levels()
    assert np.all(block.qa[0] == 3.0)
