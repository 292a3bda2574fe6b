"""Named scene variants: [variants.NAME] override tables applied in order, before --set."""

import pytest

from blastfsi.core.errors import SceneError
from blastfsi.core.scene import Scene
from blastfsi.tools.cli import main

# `reg` (conftest.py): config-only components box, blob, mat and the couplings glue (beta) and tie


def scene_dict():
    return {"name": "t",
            "background": {"type": "box", "upper": [2.0, 2.0], "cells": 4},
            "bodies": [{"name": "b", "solid": {"type": "blob", "lower": [0.5, 0.5]},
                        "material": {"type": "mat"}}],
            "coupling": {"type": "glue", "beta": 2.0},
            "time": {"end": 1.0, "dt": 0.1},
            "variants": {
                "fine": {"background.cells": 16, "bodies.b.solid.cells": 9,
                         "time": {"dt": 0.025}},
                "tie": {"coupling": {"type": "tie"}, "time.dt": 0.5},
                "beta9": {"coupling": {"beta": 9.0}},
            }}


def test_no_variant_leaves_the_scene_and_lists_the_names(reg):
    s = Scene.from_dict(scene_dict(), registry=reg)
    assert s.background.config.cells == 4 and s.coupling.config.beta == 2.0
    assert s.variants == ("fine", "tie", "beta9") and s.name == "t"


def test_dotted_keys_are_paths_and_tables_merge(reg):
    s = Scene.from_dict(scene_dict(), registry=reg, variants=["fine"])
    assert s.background.config.cells == 16
    assert s.background.config.upper == (2.0, 2.0)     # merged, not replaced
    assert s.bodies[0].solid.config.cells == 9         # body addressed by name
    assert s.time.dt == 0.025 and s.time.end == 1.0    # `time` table merged into [time]
    assert s.name == "t-fine"


def test_a_new_component_type_replaces_the_table(reg):
    # beta would be an unknown key of `tie`: it must not leak from the penalty table
    s = Scene.from_dict(scene_dict(), registry=reg, variants=["tie"])
    assert s.coupling.type == "tie" and s.time.dt == 0.5
    s = Scene.from_dict(scene_dict(), registry=reg, variants=["beta9"])
    assert s.coupling.type == "glue" and s.coupling.config.beta == 9.0


def test_variants_apply_in_order_then_overrides(reg):
    s = Scene.from_dict(scene_dict(), ["time.dt=0.2"], reg, variants=["fine", "tie"])
    assert s.background.config.cells == 16 and s.coupling.type == "tie"
    assert s.time.dt == 0.2                            # --set comes last
    assert s.name == "t-fine-tie"
    s = Scene.from_dict(scene_dict(), registry=reg, variants=["tie", "fine"])
    assert s.time.dt == 0.025                          # the later variant wins


def test_unknown_variant_names_the_known_ones(reg):
    with pytest.raises(SceneError, match=r"unknown variant 'fien'.*fine, tie.*did you mean"):
        Scene.from_dict(scene_dict(), registry=reg, variants=["fien"])


def test_malformed_variants_table(reg):
    d = scene_dict()
    d["variants"] = {"fine": 3}
    with pytest.raises(SceneError, match="variants"):
        Scene.from_dict(d, registry=reg)
    d = scene_dict()
    d["variants"] = {"bad": {"bodies.zz.solid.cells": 3}}
    with pytest.raises(SceneError, match=r"variants\.bad\.bodies\.zz.*no entry with this name"):
        Scene.from_dict(d, registry=reg, variants=["bad"])


def test_cli_check_applies_variants(tmp_path, capsys):
    # a real scene: a fluid box alone (built-in iga_fluid), so the CLI path is exercised whole
    path = tmp_path / "box.toml"
    path.write_text('name = "box"\n[background]\ntype = "iga_fluid"\nupper = [1.0, 1.0]\n'
                    'elements = [4, 4]\n[time]\nend = 1e-3\n'
                    '[variants.fine]\n"background.elements" = [8, 8]\n')
    assert main(["check", str(path), "--variant", "fine", "--build"]) == 0
    out = capsys.readouterr().out
    assert "'box-fine' is valid" in out and "variants: fine" in out
    assert "shape (100, 4)" in out                     # (8 + 2)² quadratic control points
    assert main(["check", str(path), "--variant", "coarse"]) == 2


def test_cli_output_into_a_closed_pipe_is_not_a_traceback(tmp_path):
    """``blastfsi check SCENE | head -1``: the reader closes the pipe before the summary ends."""
    import subprocess
    import sys

    path = tmp_path / "box.toml"
    path.write_text('name = "box"\n[background]\ntype = "iga_fluid"\nupper = [1.0, 1.0]\n'
                    'elements = [4, 4]\n[time]\nend = 1e-3\n')
    proc = subprocess.Popen([sys.executable, "-c", "from blastfsi.tools.cli import main; "
                             "import sys; sys.exit(main(sys.argv[1:]))", "check", str(path)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    proc.stdout.close()                               # the reader is gone before any output
    err = proc.stderr.read().decode()
    assert proc.wait() == 0 and "Traceback" not in err, err
