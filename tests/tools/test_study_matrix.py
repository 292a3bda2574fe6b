"""Study files: matrix expansion, slugs, override text, QoIs and input errors (no runs)."""

from pathlib import Path

import numpy as np
import pytest

from blastfsi.core.errors import SceneError
from blastfsi.core.scene import Scene, parse_override
from blastfsi.tools.study import load_study
from blastfsi.tools.study.matrix import toml_literal
from blastfsi.tools.study.qoi import Qoi

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def write(tmp_path, text, scene="name = 's'\n[time]\nend = 1.0\n"):
    (tmp_path / "scene.toml").write_text(scene)
    path = tmp_path / "study.toml"
    path.write_text(text)
    return path


def test_product_order_slugs_and_overrides(tmp_path):
    study = load_study(write(tmp_path, """
        scene = "scene.toml"
        variants = ["base"]
        [set]
        "time.end" = 2.0
        [matrix.variants]
        coupling = ["penalty", ["strong", "fast"], []]
        [matrix.set]
        "coupling.beta" = [0.3333333333333333, 9]
        "background.elements" = [[20, 20], [40, 40]]
    """))
    # 3 coupling entries x 2 betas x 2 meshes, the last axis fastest (itertools.product order)
    assert len(study.points) == 12
    first, second, last = study.points[0], study.points[1], study.points[-1]
    assert first.slug == "coupling-penalty_beta-0.333333_elements-20x20"
    assert second.slug == "coupling-penalty_beta-0.333333_elements-40x40"
    assert last.slug == "coupling-none_beta-9_elements-40x40"
    assert study.points[4].variants == ("base", "strong", "fast")
    assert last.variants == ("base",)
    # fixed overrides first, then the matrix's, so a matrix value would win
    assert first.overrides == ("time.end=2.0", "coupling.beta=0.3333333333333333",
                               "background.elements=[20, 20]")
    assert dict(first.params) == {"coupling": "penalty", "coupling.beta": 0.3333333333333333,
                                  "background.elements": "[20, 20]"}
    assert study.columns()[:4] == ["run", "coupling", "coupling.beta", "background.elements"]


def test_one_at_a_time_varies_each_axis_alone_around_the_first_values(tmp_path):
    study = load_study(write(tmp_path, """
        scene = "scene.toml"
        [matrix]
        mode = "one_at_a_time"
        [matrix.variants]
        rk = [[], ["rk1"]]
        [matrix.set]
        "background.degree" = [2, 1, 3]
        "time.passes" = [3, 2, 4]
    """))
    # base + (2 - 1) + (3 - 1) + (3 - 1) = 6 runs, not the product's 18
    got = [dict(p.params) for p in study.points]
    assert got == [
        {"rk": "none", "background.degree": 2, "time.passes": 3},
        {"rk": "rk1", "background.degree": 2, "time.passes": 3},
        {"rk": "none", "background.degree": 1, "time.passes": 3},
        {"rk": "none", "background.degree": 3, "time.passes": 3},
        {"rk": "none", "background.degree": 2, "time.passes": 2},
        {"rk": "none", "background.degree": 2, "time.passes": 4},
    ]
    assert study.points[1].variants == ("rk1",)
    assert study.points[5].overrides == ("background.degree=2", "time.passes=4")


def test_slug_falls_back_to_exact_values_and_full_paths(tmp_path):
    study = load_study(write(tmp_path, """
        scene = "scene.toml"
        [matrix.set]
        "a.x" = [1.0000001, 1.0000002]   # equal to 6 digits: the slug shows them exactly
        "b.x" = ["p q/r"]                # same last key as a.x: the full path labels both
    """))
    assert [p.slug for p in study.points] == ["a.x-1.0000001_b.x-p_q_r",
                                              "a.x-1.0000002_b.x-p_q_r"]


def test_no_matrix_is_one_run(tmp_path):
    study = load_study(write(tmp_path, 'scene = "scene.toml"\n'))
    assert [p.slug for p in study.points] == ["base"] and study.name == "study"


@pytest.mark.parametrize("value", [3, -2.5e-7, 1e300, True, "strong", "a \"q\" \\ b",
                                   [1, 2.5], {"type": "penalty", "beta": 3.0},
                                   [{"p": 1.0}, {"p": 2.0}], float("inf")])
def test_override_text_reads_back_as_the_value(value):
    # the --set parser (tomllib) is the reference: it must give back exactly the value
    parts, parsed = parse_override(f"coupling.x={toml_literal(value)}")
    assert parts == ["coupling", "x"] and parsed == value


@pytest.mark.parametrize("text, path", [
    ('scene = "scene.toml"\nmatrixx = 1\n', "matrixx"),
    ('scene = "nothere.toml"\n', "scene"),
    ('scene = "scene.toml"\n[matrix.set]\n"coupling.beta" = []\n', "matrix.set.coupling.beta"),
    ('scene = "scene.toml"\n[matrix.variants]\nc = [1]\n', "matrix.variants.c[0]"),
    ('scene = "scene.toml"\n[matrix.variants]\nc = ["a", "a"]\n', "matrix.variants.c"),
    ('scene = "scene.toml"\n[qoi.q]\ncolumn = "p"\nstat = "mean"\n', "qoi.q.stat"),
    ('scene = "scene.toml"\n[qoi.q]\ncolumn = "p"\nstat = "at"\n', "qoi.q"),
    ('scene = "scene.toml"\n[qoi.status]\ncolumn = "p"\n', "qoi.status"),
    ('scene = "scene.toml"\n[matrix.set]\n"a.b" = [1, 1]\n', "matrix.set.a.b"),
])
def test_bad_study_files_name_the_key(tmp_path, text, path):
    with pytest.raises(SceneError) as err:
        load_study(write(tmp_path, text))
    assert err.value.path == path


def test_qoi_reductions_of_a_known_series():
    # a hand-made series: t = 0, 1, 2, 3 s and x = 5, 7, 4, 6 (so x - x0 = 0, 2, -1, 1)
    series = {"time": np.array([0.0, 1.0, 2.0, 3.0]), "x": np.array([5.0, 7.0, 4.0, 6.0])}
    assert Qoi("x").evaluate(series) == 6.0
    assert Qoi("x", stat="max").evaluate(series) == 7.0
    assert Qoi("x", stat="min", minus_initial=True).evaluate(series) == -1.0
    assert Qoi("x", stat="at", time=1.25).evaluate(series) == 7.0 - 0.25 * 3.0  # linear
    assert np.isnan(Qoi("x", stat="at", time=3.5).evaluate(series))  # after the last row
    with pytest.raises(SceneError, match="did you mean 'x'") as err:
        Qoi("xx").check("q", list(series), end_time=3.0)
    assert err.value.path == "qoi.q.column"
    with pytest.raises(SceneError, match="after the run's end time"):
        Qoi("x", stat="at", time=4.0).check("q", list(series), end_time=3.0)


def test_shipped_chamber_beta_study_lists_its_four_runs():
    study = load_study(EXAMPLES / "studies" / "chamber_beta.toml")
    assert study.scene_path == EXAMPLES / "chamber_detonation.toml"
    betas = [dict(p.params)["coupling.beta"] for p in study.points]
    assert betas == [1 / 3, 1.0, 3.0, 9.0]  # the paper's β values (§4.1)
    assert [p.slug for p in study.points] == ["beta-0.333333", "beta-1", "beta-3", "beta-9"]
    for point, beta in zip(study.points, betas):
        scene = Scene.from_toml(study.scene_path, point.overrides, variants=point.variants)
        assert scene.coupling.type == "penalty" and scene.coupling.config.beta == beta
        assert tuple(scene.background.config.elements) == (20, 20)  # the coarse level
    assert set(study.qois) == {"bar_dx_1p5ms", "p_right_wall_max", "fsi_force_x_final",
                               "fsi_impulse_x_final"}


@pytest.mark.parametrize("name, levels, couplings", [
    ("brittle_levels", ((30, 30), (40, 40), (60, 60)), ("strong", "penalty", "damaged_penalty")),
    ("ductile_levels", ((30, 30), (40, 40), (60, 60)), ("strong", "penalty", "damaged_penalty")),
    ("chamber_levels", ((20, 20), (40, 40), (80, 80)), ("strong", "penalty")),
])
def test_shipped_level_studies_cover_every_level_and_coupling(name, levels, couplings):
    """Each paper example at its three grids (SCENES.md) under each of its couplings, once,
    each run at its level's step (the scene's own pairing of level and coupling variants)."""
    study = load_study(EXAMPLES / "studies" / f"{name}.toml")
    seen = []
    for point in study.points:
        scene = Scene.from_toml(study.scene_path, point.overrides, variants=point.variants)
        seen.append((tuple(scene.background.config.elements), scene.coupling.type))
        body = scene.bodies[0]
        spacing = body.solid.config.geometry.spacing
        # the paper's steps scale with the point spacing at a fixed coupling (SCENES.md)
        assert scene.time.dt / spacing == pytest.approx(
            _step_per_spacing(study, scene.coupling.type), rel=1e-9), point.slug
    assert sorted(seen) == sorted((lv, c) for lv in levels for c in couplings)


def _step_per_spacing(study, coupling: str) -> float:
    """Δt/h of the study's coarse run of ``coupling`` (its first point with that coupling)."""
    for point in study.points:
        scene = Scene.from_toml(study.scene_path, point.overrides, variants=point.variants)
        if scene.coupling.type == coupling:
            return scene.time.dt / scene.bodies[0].solid.config.geometry.spacing
    raise AssertionError(coupling)
