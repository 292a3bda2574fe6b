"""Scene validation: every malformed input ends in SceneError naming the key path."""

import string
from pathlib import Path

import hypothesis.strategies as st
import pytest
from hypothesis import given, settings

from blastfsi.core.blocks import DtLimit
from blastfsi.core.errors import BlastFSIError, SceneError
from blastfsi.core.registry import Registry
from blastfsi.core.scene import Scene, apply_override, parse_override


def scene_dict():
    return {"name": "t",
            "background": {"type": "box", "upper": [2.0, 2.0]},
            "bodies": [{"name": "b", "solid": {"type": "blob", "lower": [0.5, 0.5]},
                        "material": {"type": "mat"}}],
            "coupling": {"type": "glue", "beta": 2.0},
            "time": {"end": 1.0}}


def test_valid_scene_and_overrides(reg):
    s = Scene.from_dict(scene_dict(), ["coupling.beta=3", "bodies.b.solid.cells=7",
                                       "bodies[0].material.density=2.5", "time.passes=4"], reg)
    assert s.coupling.config.beta == 3.0
    assert s.bodies[0].solid.config.cells == 7
    assert s.bodies[0].material.config.density == 2.5
    assert s.time.passes == 4


def test_validate_resolves_through_the_registry_it_is_given(reg):
    """The fake components exist only in ``reg``: the scene's own registry (the default) and an
    explicit one accept them, an empty registry knows none of them."""
    s = Scene.from_dict(scene_dict(), registry=reg)
    s.validate()
    s.validate(reg)
    with pytest.raises(SceneError) as info:
        s.validate(Registry())
    assert info.value.path == "background.type"


@pytest.mark.parametrize("override, path, words", [
    ("coupling.betta=3", "coupling.betta", "did you mean 'beta'"),
    ("time.end=-1", "time", "positive"),
    ("time.passes=0", "time", "passes"),
    ("bodies.b.solid.cells=0", "bodies[0].solid", "cells must be >= 1"),
    ("bodies.b.solid.cells=2.5", "bodies[0].solid.cells", "integer"),
    ("coupling.type='glu'", "coupling.type", "did you mean 'glue'"),
    ("bodies.b.solid.upper=[3.0, 1.0]", "bodies[0].solid", "outside the background"),
    ("bodies.c.name='x'", "bodies.c", "no entry with this name"),
    ("tiem.end=1", "tiem", "did you mean 'time'"),
    ("time.dt=2.0", "time.dt", "exceeds the end time"),
])
def test_errors_name_key_and_value(reg, override, path, words):
    with pytest.raises(SceneError) as info:
        Scene.from_dict(scene_dict(), [override], reg)
    assert info.value.path == path, str(info.value)
    assert words in str(info.value)
    assert "\n" not in str(info.value)


def test_incompatible_parts(reg):
    d = scene_dict()
    del d["coupling"]
    with pytest.raises(SceneError, match="needs a coupling"):
        Scene.from_dict(d, (), reg)
    d = scene_dict()
    d["coupling"]["requires_damage"] = True
    with pytest.raises(SceneError, match="no damage model"):
        Scene.from_dict(d, (), reg)
    with pytest.raises(SceneError, match="empty"):
        Scene.from_dict({"time": {"end": 1.0}}, (), reg)


def test_toml_file_errors(tmp_path, reg):
    bad = tmp_path / "bad.toml"
    bad.write_text("time = {end = ")
    with pytest.raises(SceneError, match="not valid TOML"):
        Scene.from_toml(bad, registry=reg)
    with pytest.raises(SceneError, match="cannot read"):
        Scene.from_toml(tmp_path / "missing.toml", registry=reg)


def test_override_parsing():
    assert parse_override("a.b[2].c=1e-3") == (["a", "b", "2", "c"], 1e-3)
    assert parse_override("coupling.type=penalty") == (["coupling", "type"], "penalty")
    d = {}
    apply_override(d, "x.y=[1, 2]")
    assert d == {"x": {"y": [1, 2]}}
    with pytest.raises(SceneError, match="dotted.key=value"):
        parse_override("nothing")


@pytest.mark.parametrize("word, value", [("true", True), ("false", False), ("True", True),
                                         ("False", False), ("FALSE", False), (" false ", False)])
def test_override_reads_the_usual_boolean_spellings(word, value):
    # TOML's true/false and Python's True/False (session 7's user trial: --set ...=False was
    # refused while the TOML spelling worked)
    parts, parsed = parse_override(f"background.stabilization.limiter={word}")
    assert parts == ["background", "stabilization", "limiter"]
    assert parsed is value


def test_override_boolean_in_a_scene_and_a_clear_error_otherwise():
    scene_file = Path(__file__).resolve().parents[2] / "examples" / "chamber_detonation.toml"
    for word in ("False", "false"):
        scene = Scene.from_toml(scene_file, [f"background.stabilization.limiter={word}"])
        assert scene.background.config.stabilization.limiter is False
    with pytest.raises(SceneError, match=r"background\.stabilization\.limiter: expected true "
                                         r"or false \(got 'yes'\).*True or False"):
        Scene.from_toml(scene_file, ["background.stabilization.limiter=yes"])


# -- fuzz: arbitrary malformed scenes --------------------------------------------------------

KEYS = ["name", "background", "bodies", "coupling", "time", "output", "type", "beta", "upper",
        "lower", "cells", "end", "dt", "passes", "rho_inf", "solid", "material", "density", "x"]
leaves = st.one_of(st.none(), st.booleans(), st.integers(-5, 5),
                   st.floats(allow_nan=True, allow_infinity=True), st.text(string.printable,
                                                                          max_size=5),
                   st.sampled_from(["box", "blob", "mat", "glue"]))
values = st.recursive(leaves, lambda kids: st.one_of(
    st.lists(kids, max_size=3), st.dictionaries(st.sampled_from(KEYS), kids, max_size=4)),
    max_leaves=12)


def mutate(base, data):
    """Replace or insert a random value at a random path of a valid scene."""
    node = base
    path = data.draw(st.lists(st.sampled_from(KEYS + [0, 1]), min_size=1, max_size=4))
    for key in path[:-1]:
        nxt = node[key] if (isinstance(node, dict) and key in node) or (
            isinstance(node, list) and isinstance(key, int) and key < len(node)) else None
        if not isinstance(nxt, dict | list):
            break
        node = nxt
    value = data.draw(values)
    if isinstance(node, dict):
        node[path[-1] if isinstance(path[-1], str) else "x"] = value
    elif isinstance(node, list) and node:
        node[0] = value
    return base


@settings(max_examples=300, deadline=None)
@given(data=st.data())
def test_fuzz_malformed_scenes_raise_own_error(reg, data):
    d = mutate(scene_dict(), data)
    try:
        Scene.from_dict(d, (), reg)
    except SceneError as err:
        assert err.path is not None and str(err)
    except BlastFSIError as err:  # pragma: no cover - must be SceneError for scene input
        pytest.fail(f"unexpected {type(err).__name__}: {err}")


@settings(max_examples=100, deadline=None)
@given(text=st.text(max_size=60))
def test_fuzz_random_toml_text(tmp_path_factory, reg, text):
    path = tmp_path_factory.mktemp("fz") / "s.toml"
    path.write_text(text, encoding="utf-8")
    try:
        Scene.from_toml(path, registry=reg)
    except SceneError:
        pass


def test_dt_limit_ordering():
    assert min([DtLimit(2.0, "a"), DtLimit(1.0, "b")]).reason == "b"


def test_dt_auto_restores_the_automatic_step(reg):
    # a fixed step in the file can be switched back to automatic from --set or a variant
    d = scene_dict()
    d["time"]["dt"] = 0.1
    assert Scene.from_dict(d, (), reg).time.dt == 0.1
    assert Scene.from_dict(d, ["time.dt=auto"], reg).time.dt is None
    with pytest.raises(SceneError, match="time.dt"):
        Scene.from_dict(d, ["time.dt=often"], reg)
