"""Whole-scene checks that no single table can make: where things lie, how big the run is.

Each function takes the parts of a :class:`~.scene.Scene` and raises :class:`SceneError` with
the key path of the offending entry. They use only what a component's config offers, all of it
optional (documented in ``core/hookspecs.py``):

* ``bounds() -> (lower, upper)``: the domain of a background, the bounding box of a body;
* ``contains(points) -> bool array``: whether points lie strictly inside a body's shape (without
  it the bounding box stands for the shape);
* ``probe_fields``: the field names a background can sample;
* ``estimate_bytes() -> int``: the memory the built part will hold, known before it is built.
"""

from __future__ import annotations

import os

import numpy as np

from .errors import SceneError, did_you_mean

#: samples per direction of the box where two bodies' bounding boxes intersect
OVERLAP_SAMPLES = 64


def check_name(name, path: str) -> None:
    """A name that becomes a directory, a file or an HDF5 group: no path separators, no ``..``,
    no control characters, not empty, at most 200 characters."""
    if not isinstance(name, str):
        raise SceneError(path, "expected a string", value=name)
    bad = ("/" in name or "\\" in name or ".." in name or name.strip() == ""
           or any(ord(c) < 32 for c in name) or len(name) > 200)
    if bad:
        raise SceneError(path, "not a safe name: it must not be empty, hold '/', '\\\\', '..' "
                         "or control characters, or exceed 200 characters", value=name,
                         hint="use letters, digits, '_', '-' and '.'")


def _bounds(config, path: str):
    try:
        lo, hi = (np.asarray(v, float) for v in config.bounds())
    except (ValueError, OSError) as err:
        raise SceneError(path, str(err)) from None
    return lo, hi


def check_inside(scene) -> None:
    """Bodies and probes inside the background domain; probes on a field it knows."""
    for i, probe in enumerate(scene.output.probes):
        if scene.background is None:
            raise SceneError(f"output.probes[{i}]", "field probes need a background",
                             value=probe.name)
    if scene.background is None:
        return
    config = scene.background.config
    fields = getattr(config, "probe_fields", None)
    if fields is not None:
        for i, probe in enumerate(scene.output.probes):
            if probe.field not in fields:
                raise SceneError(f"output.probes[{i}].field", "not a field of the background",
                                 value=probe.field, hint=did_you_mean(probe.field, fields))
    if not hasattr(config, "bounds"):
        return
    lo, hi = _bounds(config, "background")
    domain = f"{lo.tolist()}–{hi.tolist()}"
    for i, probe in enumerate(scene.output.probes):
        x = np.asarray(probe.point, float)
        if x.shape != lo.shape or np.any(x < lo) or np.any(x > hi):
            raise SceneError(f"output.probes[{i}].point", f"probe {probe.name!r} lies outside "
                             f"the background domain {domain}", value=list(probe.point))
    for i, body in enumerate(scene.bodies):
        if not hasattr(body.solid.config, "bounds"):
            continue
        blo, bhi = _bounds(body.solid.config, f"bodies[{i}].solid")
        if np.any(blo < lo) or np.any(bhi > hi):
            raise SceneError(f"bodies[{i}].solid", f"body {body.name!r} lies outside the "
                             f"background domain {domain}", value=[blo.tolist(), bhi.tolist()],
                             hint="move the body or enlarge the domain")


def check_overlaps(bodies) -> None:
    """No two bodies share area, unless one of them sets ``allow_overlap = true``."""
    boxes = [(_bounds(b.solid.config, f"bodies[{i}].solid")
              if hasattr(b.solid.config, "bounds") else None) for i, b in enumerate(bodies)]
    for j, b in enumerate(bodies):
        for i in range(j):
            a = bodies[i]
            if a.allow_overlap or b.allow_overlap or boxes[i] is None or boxes[j] is None:
                continue
            if _overlap(a.solid.config, b.solid.config, boxes[i], boxes[j]):
                raise SceneError(f"bodies[{j}]", f"body {b.name!r} overlaps body {a.name!r}",
                                 hint="move one of them, or set allow_overlap = true on one "
                                 "of them if they are meant to share space")


def _overlap(ca, cb, box_a, box_b) -> bool:
    lo = np.maximum(box_a[0], box_b[0])
    hi = np.minimum(box_a[1], box_b[1])
    if np.any(hi <= lo):  # boxes apart or touching
        return False
    if not (hasattr(ca, "contains") and hasattr(cb, "contains")):
        return True
    # cell centres of a grid on the intersection box: both shapes must contain one of them
    t = (np.arange(OVERLAP_SAMPLES) + 0.5) / OVERLAP_SAMPLES
    axes = [lo[k] + t * (hi[k] - lo[k]) for k in range(lo.size)]
    x = np.stack([g.ravel() for g in np.meshgrid(*axes, indexing="ij")], axis=1)
    return bool(np.any(np.asarray(ca.contains(x)) & np.asarray(cb.contains(x))))


def check_times(time, output) -> None:
    """Field output times inside the run [0, time.end]."""
    for i, t in enumerate(output.fields_at):
        if not 0.0 <= t <= time.end:
            raise SceneError(f"output.fields_at[{i}]", f"outside the run [0, {time.end:g}] s",
                             value=t, hint="give times between 0 and time.end")


def check_steps(time, limits, stable_dt: float | None = None) -> None:
    """The run must reach ``time.end`` within ``limits.max_steps`` (unless ``time.max_steps``
    stops it earlier): ``end = 1e308`` would otherwise run for ever. A fixed dt is counted
    exactly; an automatic one only once the parts are built, from the first ``stable_dt``
    (``time.safety`` × it per step: an estimate, the stable step changes as the run goes)."""
    if time.dt is not None:
        dt, what = time.dt, f"steps of dt = {time.dt:g} s"
    elif stable_dt is not None and stable_dt > 0:
        dt = min(time.safety * stable_dt, time.end)
        what = (f"steps of the automatic dt, about {dt:.3g} s (time.safety = {time.safety:g} "
                f"× the first stable dt {stable_dt:.3g} s)")
    else:
        return
    steps = time.end / dt
    if time.max_steps is not None:
        steps = min(steps, time.max_steps)
    if steps > limits.max_steps:
        raise SceneError("time.end", f"reaching it takes {steps:.3g} {what}, more than "
                         f"limits.max_steps = {limits.max_steps:g}", value=time.end,
                         hint="shorten the run, or raise limits.max_steps")


def estimated_parts(scene) -> list[tuple[str, int]]:
    """(key path, estimated bytes) of each part whose config can estimate its size."""
    parts = []
    if scene.background is not None:
        parts.append(("background", scene.background.config))
    parts += [(f"bodies[{i}].solid", b.solid.config) for i, b in enumerate(scene.bodies)]
    sizes = []
    for path, config in parts:
        estimate = getattr(config, "estimate_bytes", None)
        if estimate is None:
            continue
        try:
            sizes.append((path, int(estimate())))
        except (ValueError, OSError, ArithmeticError) as err:  # 1/h² of a spacing of 1e-300
            raise SceneError(path, f"cannot estimate its size: {err}") from None
    return sizes


def available_memory() -> int | None:
    """Bytes of memory available to a new run now (Linux ``MemAvailable``; else the physical
    memory; None where neither is known)."""
    try:
        with open("/proc/meminfo") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024  # the value is in kB
    except OSError:
        pass
    try:
        return os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError, AttributeError):
        return None


def check_memory(scene, available: int | None = None) -> None:
    """Refuse a scene whose parts together would need more than ``limits.memory_fraction`` of
    the available memory, naming the size and the largest part."""
    sizes = estimated_parts(scene)
    if not sizes:
        return
    available = available_memory() if available is None else available
    if available is None:
        return
    total = sum(b for _, b in sizes)
    allowed = scene.limits.memory_fraction * available
    if total <= allowed:
        return
    path, largest = max(sizes, key=lambda item: item[1])
    raise SceneError(path, f"the scene needs about {_gib(total)} GiB ({path}: {_gib(largest)} "
                     f"GiB), more than limits.memory_fraction = {scene.limits.memory_fraction:g}"
                     f" of the {_gib(available)} GiB available",
                     hint="coarsen it (fewer elements, a larger spacing), or raise "
                     "limits.memory_fraction on a machine that has the memory")


def _gib(n: float) -> str:
    return f"{n / 2**30:.3g}"
