"""The study file: which scene, what every run shares, the matrix, and the quantities of interest.

Layout (``docs/study.md`` has the full description)::

    name = "chamber_beta"                  # optional; default: the file's stem
    scene = "../chamber_detonation.toml"   # relative to this file
    variants = ["coarse"]                  # applied to every run, first
    [set]                                  # overrides of every run: dotted path = value
    "output.fields" = false
    [matrix]
    mode = "product"                       # or "one_at_a_time" (see .matrix)
    [matrix.variants]                      # variant axes: name = [variant or [variants], ...]
    coupling = ["penalty", "strong"]
    [matrix.set]                           # override axes: "dotted.path" = [values]
    "coupling.beta" = [0.3333333333333333, 1.0, 3.0, 9.0]
    [qoi.impulse_x]                        # quantities of interest (see .qoi)
    column = "bar_fsi_impulse_x"
"""

from __future__ import annotations

import tomllib
from pathlib import Path
from typing import Literal

import attrs

from blastfsi.core.config import from_mapping, meta
from blastfsi.core.errors import SceneError

from .matrix import Axis, RunPoint, expand, set_axis, set_labels, toml_literal, variant_axis
from .qoi import Qoi

# Columns the summary table always has; axis and QoI names must differ from them.
RESULT_COLUMNS = ("status", "message", "wall_time_s", "peak_rss_mib", "steps", "t_end",
                  "resumed_from_step")


@attrs.frozen
class MatrixTable:
    mode: Literal["product", "one_at_a_time"] = attrs.field(
        default="product", metadata=meta("every combination, or each axis varied alone around "
                                         "the first values"))
    variants: dict = attrs.field(factory=dict, metadata=meta("axis name = [variants, ...]"))
    set: dict = attrs.field(factory=dict, metadata=meta('"dotted.path" = [values, ...]'))


@attrs.frozen
class StudyFile:
    """The TOML layout of a study file, checked key by key."""

    scene: str = attrs.field(metadata=meta("scene file, relative to the study file"))
    name: str | None = attrs.field(default=None, metadata=meta("study name (default: stem)"))
    variants: tuple[str, ...] = attrs.field(default=(), metadata=meta("variants of every run"))
    set: dict = attrs.field(factory=dict, metadata=meta("overrides of every run"))
    matrix: MatrixTable = attrs.field(factory=MatrixTable)
    qoi: dict = attrs.field(factory=dict, metadata=meta("name = {column, stat, time, ...}"))


@attrs.frozen
class Study:
    """A loaded study: its runs (``points``) and how to build and summarise each."""

    name: str
    path: Path
    scene_path: Path
    axes: tuple[Axis, ...]
    points: tuple[RunPoint, ...]
    qois: dict[str, Qoi]

    def columns(self) -> list[str]:
        """The summary table's columns, in order."""
        return ["run", *(a.column for a in self.axes), *RESULT_COLUMNS[:2], *self.qois,
                *RESULT_COLUMNS[2:]]


def load_study(path) -> Study:
    """Read and check a study file; raises SceneError naming the key path."""
    path = Path(path)
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except OSError as err:
        raise SceneError("", f"cannot read study file {str(path)!r}: {err.strerror}") from None
    except tomllib.TOMLDecodeError as err:
        raise SceneError("", f"{path.name} is not valid TOML: {err}") from None
    spec = from_mapping(StudyFile, data)
    scene_path = (path.parent / spec.scene).resolve()
    if not scene_path.is_file():
        raise SceneError("scene", "no such scene file", value=str(scene_path),
                         hint="give the path relative to the study file")
    axes = _axes(spec.matrix)
    qois = {name: from_mapping(Qoi, table, f"qoi.{name}") for name, table in spec.qoi.items()}
    _check_columns(axes, qois)
    overrides = tuple(f"{key}={toml_literal(value)}" for key, value in spec.set.items())
    return Study(name=spec.name or path.stem, path=path.resolve(), scene_path=scene_path,
                 axes=axes, points=expand(axes, spec.variants, overrides, spec.matrix.mode),
                 qois=qois)


def _axes(matrix: MatrixTable) -> tuple[Axis, ...]:
    axes = [variant_axis(name, entries) for name, entries in matrix.variants.items()]
    labels = set_labels(list(matrix.set), {a.label for a in axes})
    axes += [set_axis(p, entries, labels[p]) for p, entries in matrix.set.items()]
    return tuple(axes)


def _check_columns(axes, qois) -> None:
    taken = {"run", *RESULT_COLUMNS}
    for where, name in [*((f"matrix.{a.kind}", a.column) for a in axes),
                        *(("qoi", q) for q in qois)]:
        if name in taken:
            raise SceneError(f"{where}.{name}", "this name is already a summary column",
                             hint=f"rename it; taken: {', '.join(sorted(taken))}")
        taken.add(name)
