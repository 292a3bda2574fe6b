"""The study matrix: axes of variant lists or override values, their product, readable slugs.

A *variants* axis has a name and a list of entries, each a variant name or a list of names
applied together (``[]`` applies none). A *set* axis is an override path with a list of values.
Every point of the Cartesian product is one run (``mode = "product"``, the default), or, with
``mode = "one_at_a_time"``, the base point (every axis at its first value) and each axis varied
alone through its other values around it (a cost-knob study: 1 + Σ(nᵢ − 1) runs). Runs are named
by a slug of their axis values (``coupling-penalty_beta-0.333333``), also their directory name.
"""

from __future__ import annotations

import itertools
import json
import math
import re
from typing import Literal

import attrs

from blastfsi.core.errors import SceneError

SLUG_SAFE = re.compile(r"[^A-Za-z0-9.+-]+")  # anything else in a value becomes "_"
MAX_SLUG = 200  # below the 255-byte file-name limit, with room for suffixes


@attrs.frozen
class Axis:
    """One matrix dimension and the text of each of its values in slugs."""

    column: str            # summary-table column: the axis name, or the override path
    label: str             # its short name in slugs
    kind: Literal["variants", "set"]
    values: tuple          # variants: tuples of names; set: TOML values
    texts: tuple[str, ...]


@attrs.frozen
class RunPoint:
    """One run of the study: its slug, its axis values and what builds its scene."""

    slug: str
    params: tuple[tuple[str, object], ...]  # (summary column, value) per axis
    variants: tuple[str, ...]
    overrides: tuple[str, ...]              # "--set" strings, after the variants


def variant_axis(name: str, entries) -> Axis:
    where = f"matrix.variants.{name}"
    if not isinstance(entries, list) or not entries:
        raise SceneError(where, "expected a non-empty array of variant names", value=entries,
                         hint='e.g. coupling = ["penalty", "strong"]')
    values = []
    for i, entry in enumerate(entries):
        names = [entry] if isinstance(entry, str) else entry
        if not isinstance(names, list) or not all(isinstance(n, str) for n in names):
            raise SceneError(f"{where}[{i}]", "expected a variant name or an array of names",
                             value=entry)
        values.append(tuple(names))
    texts = tuple("+".join(v) or "none" for v in values)
    return Axis(name, name, "variants", tuple(values), _unique(texts, where))


def set_axis(path: str, entries, label: str) -> Axis:
    where = f"matrix.set.{path}"
    if not isinstance(entries, list) or not entries:
        raise SceneError(where, "expected a non-empty array of values", value=entries,
                         hint='e.g. "coupling.beta" = [1.0, 3.0]')
    texts = tuple(value_text(v) for v in entries)
    if len(set(texts)) < len(texts):
        texts = tuple(value_text(v, exact=True) for v in entries)
    return Axis(path, label, "set", tuple(entries), _unique(texts, where))


def set_labels(paths: list[str], taken: set[str]) -> dict[str, str]:
    """Short slug labels: the last key of each path, or the whole path where that is ambiguous."""
    last = [p.split(".")[-1] for p in paths]
    return {p: (s if last.count(s) == 1 and s not in taken else p) for p, s in zip(paths, last)}


def combinations(axes: tuple[Axis, ...], mode: str):
    """Index tuples (one value index per axis) of the runs, in order (see the module doc)."""
    if mode == "product":
        return list(itertools.product(*(range(len(a.values)) for a in axes)))
    base = (0,) * len(axes)
    return [base] + [base[:i] + (k,) + base[i + 1:]
                     for i, axis in enumerate(axes) for k in range(1, len(axis.values))]


def expand(axes: tuple[Axis, ...], variants: tuple[str, ...],
           overrides: tuple[str, ...], mode: str = "product") -> tuple[RunPoint, ...]:
    """Every run of the matrix: fixed variants, then the axes' variants; fixed overrides,
    then the axes' overrides (so a matrix value wins over a fixed one)."""
    points = []
    for combo in combinations(axes, mode):
        run_variants, run_overrides, params, parts = list(variants), list(overrides), [], []
        for axis, k in zip(axes, combo):
            value = axis.values[k]
            parts.append(_safe(f"{axis.label}-{axis.texts[k]}"))
            if axis.kind == "variants":
                run_variants += value
                params.append((axis.column, "+".join(value) or "none"))
            else:
                run_overrides.append(f"{axis.column}={toml_literal(value)}")
                params.append((axis.column, summary_value(value)))
        slug = "_".join(parts) or "base"
        if len(slug) > MAX_SLUG:
            raise SceneError("matrix", f"run name longer than {MAX_SLUG} characters", value=slug,
                             hint="give long values a variant of their own")
        points.append(RunPoint(slug, tuple(params), tuple(run_variants), tuple(run_overrides)))
    _unique([p.slug for p in points], "matrix")
    return tuple(points)


def value_text(value, exact: bool = False) -> str:
    """Short text of a value for a slug (floats to 6 digits unless ``exact``)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value) if exact else f"{value:.6g}"
    if isinstance(value, list):
        return "x".join(value_text(v, exact) for v in value)
    if isinstance(value, dict):
        return "+".join(f"{k}-{value_text(v, exact)}" for k, v in value.items())
    return str(value)


def summary_value(value):
    """A number or a string for the summary table (arrays and tables as TOML text)."""
    if isinstance(value, int | float | str) and not isinstance(value, bool):
        return value
    return toml_literal(value)


def toml_literal(value) -> str:
    """``value`` as TOML text, so that ``path=<text>`` is a ``--set`` override of it."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float) and not math.isfinite(value):
        return "nan" if math.isnan(value) else ("inf" if value > 0 else "-inf")
    if isinstance(value, int | float):
        return repr(value)
    if isinstance(value, str):
        return json.dumps(value)  # a TOML basic string uses the same escapes
    if isinstance(value, list):
        return "[" + ", ".join(toml_literal(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{" + ", ".join(f"{json.dumps(str(k))} = {toml_literal(v)}"
                               for k, v in value.items()) + "}"
    raise SceneError("matrix", "a value TOML cannot write", value=value)


def _safe(text: str) -> str:
    return SLUG_SAFE.sub("_", text)


def _unique(texts, where: str):
    seen = set()
    for text in texts:
        if text in seen:
            raise SceneError(where, "two runs would get the same name", value=text,
                             hint="make the values differ in their first 6 digits or labels")
        seen.add(text)
    return tuple(texts)
