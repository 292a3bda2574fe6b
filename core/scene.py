"""The scene: everything a run needs, as frozen attrs objects, checked whole at construction.

A scene is read from TOML (:meth:`Scene.from_toml`), from a mapping (:meth:`Scene.from_dict`,
both accept ``--set``-style overrides), or composed in Python from config objects (construct
:class:`Scene` directly, with :class:`ComponentSpec` entries holding plugin config objects).

TOML layout (every table except ``[time]`` is optional; a fluid *and* bodies need a coupling)::

    name = "chamber"
    [background]            # a background solver plugin; keys are the plugin's config
    type = "iga_fluid"
    [[bodies]]              # any number of bodies
    name = "bar"
    [bodies.solid]          # a solid plugin
    type = "pd"
    [bodies.material]       # a material plugin
    type = "j2"
    [bodies.damage]         # optional damage model plugin
    type = "ductile"
    [coupling]              # a coupling plugin
    type = "penalty"
    [time]                  # TimeConfig
    [output]                # OutputConfig
    [limits]                # LimitsConfig: memory and step bounds checked before anything runs

Validation is whole (:mod:`.consistency`): names that cannot leave the run directory; regions,
bodies and probes inside the domain, bodies apart unless ``allow_overlap``; output times inside
the run; a step count and an estimated memory within ``[limits]``.
"""

from __future__ import annotations

import copy
import tomllib
from pathlib import Path
from typing import Literal

import attrs

from . import consistency
from .config import ComponentSpec, convert, from_mapping, in_range, non_negative, positive
from .errors import SceneError, did_you_mean
from .keypaths import descend, nesting_depth
from .registry import Registry, get_registry
from .variants import apply_variants, split_variants

#: the deepest nesting of tables and arrays a scene may have (the deepest shipped: 5, a
#: polygon's vertices inside a region inside a background)
MAX_DEPTH = 16

KINDS_BY_KEY = {"background": "background", "solid": "solid", "material": "material",
                "damage": "damage", "coupling": "coupling"}


@attrs.frozen
class BodySpec:
    """One foreground body: a solid plugin, its material and optional damage model."""

    name: str
    solid: ComponentSpec
    material: ComponentSpec
    damage: ComponentSpec | None = None
    allow_overlap: bool = attrs.field(default=False, metadata={
        "doc": "this body may share space with others (else overlapping bodies are refused)"})


@attrs.frozen
class TimeConfig:
    """Time stepping. ``dt`` fixes the step; otherwise ``safety`` × the smallest stable limit."""

    end: float = attrs.field(validator=positive, metadata={"units": "s", "doc": "end time"})
    dt: float | Literal["auto"] | None = attrs.field(
        default=None, converter=lambda v: None if v == "auto" else v,
        validator=attrs.validators.optional(positive),
        metadata={"units": "s", "doc": "fixed time step; \"auto\" (or absent): automatic"})
    safety: float = attrs.field(default=1.0, validator=in_range(1e-6, 1.0),
                                metadata={"doc": "factor on the smallest stable-dt estimate"})
    rho_inf: float = attrs.field(default=0.5, validator=in_range(0.0, 1.0),
                                 metadata={"doc": "generalized-α spectral radius at infinity"})
    passes: int = attrs.field(default=3, validator=in_range(1, 50),
                              metadata={"doc": "corrector passes (3 is the least that is stable)"})
    solid_substeps: int = attrs.field(default=1, validator=in_range(1, 1000), metadata={
        "doc": "sub-steps each body takes per step (multi-rate; penalty couplings only): the "
        "fluid steps at dt, the bodies at dt / solid_substeps; 1: single-rate"})
    max_steps: int | None = attrs.field(default=None, validator=positive,
                                        metadata={"doc": "stop after this many steps"})
    check_every: int = attrs.field(default=1, validator=positive,
                                   metadata={"doc": "steps between instability checks"})

    def __attrs_post_init__(self):
        if self.dt is not None and self.dt > self.end:
            raise SceneError("dt", "the time step exceeds the end time", value=self.dt,
                             hint=f"give dt <= end = {self.end:g} s")


@attrs.frozen
class ProbeSpec:
    """A background field sampled at a point each series row."""

    name: str
    field: str = attrs.field(metadata={"doc": "p, rho, T, u1, u2, speed, mach"})
    point: tuple[float, ...] = attrs.field(metadata={"units": "m"})


@attrs.frozen
class OutputConfig:
    """What a run writes and how often."""

    directory: str | None = attrs.field(default=None, metadata={"doc": "run directory"})
    series_every: int = attrs.field(default=1, validator=positive,
                                    metadata={"doc": "steps between time-series rows"})
    fields_at: tuple[float, ...] = attrs.field(default=(), metadata={
        "units": "s", "doc": "times at which to write fields (the end time is always written)"})
    fields: bool = attrs.field(default=True, metadata={"doc": "write field snapshots at all"})
    checkpoint_every: int | None = attrs.field(default=None, validator=positive,
                                               metadata={"doc": "steps between checkpoints"})
    checkpoint_wall: float | None = attrs.field(default=300.0, validator=positive, metadata={
        "units": "s", "doc": "wall time between checkpoints (besides checkpoint_every and the "
        "final one); None (Python): only those"})
    probes: tuple[ProbeSpec, ...] = ()
    figures: bool = attrs.field(default=False, metadata={"doc": "write figures at the end"})
    progress_every: float = attrs.field(default=0.5, validator=non_negative,
                                        metadata={"units": "s", "doc": "progress refresh"})


@attrs.frozen
class LimitsConfig:
    """Bounds a scene must keep, checked before anything is built (``[limits]``)."""

    memory_fraction: float = attrs.field(default=0.5, validator=in_range(1e-6, 1.0), metadata={
        "doc": "refuse a scene whose parts' estimated memory exceeds this fraction of the "
               "memory available when it is checked"})
    max_steps: int = attrs.field(default=10**9, validator=positive, metadata={
        "doc": "refuse a fixed dt that needs more steps than this to reach time.end"})


@attrs.frozen
class Scene:
    """A whole simulation, validated across its parts when constructed."""

    time: TimeConfig
    name: str = "scene"
    background: ComponentSpec | None = None
    bodies: tuple[BodySpec, ...] = ()
    coupling: ComponentSpec | None = None
    output: OutputConfig = OutputConfig()
    limits: LimitsConfig = LimitsConfig()
    source: dict | None = attrs.field(default=None, eq=False, repr=False)
    variants: tuple[str, ...] = attrs.field(default=(), eq=False, repr=False,
                                            metadata={"doc": "variant names the file defines"})
    registry: Registry | None = attrs.field(default=None, eq=False, repr=False, metadata={
        "doc": "where the components come from (None: the process registry)",
        "resolved": False})

    def __attrs_post_init__(self):
        self.validate(self.registry)

    # -- construction -------------------------------------------------------------------------

    @classmethod
    def from_toml(cls, path, overrides=(), registry: Registry | None = None,
                  variants=()) -> Scene:
        """Read a scene file; apply its named ``variants`` (:mod:`.variants`) in order, then
        ``overrides``, ``"dotted.key=value"`` strings (TOML values)."""
        path = Path(path)
        try:
            text = path.read_text(encoding="utf-8")
        except OSError as err:
            raise SceneError("", f"cannot read scene file {str(path)!r}: {err.strerror}") from None
        except UnicodeDecodeError as err:
            raise SceneError("", f"{path.name} is not UTF-8 text: byte {err.start} cannot be "
                             "decoded", hint="save the file as UTF-8") from None
        try:
            data = tomllib.loads(text)
        except tomllib.TOMLDecodeError as err:
            raise SceneError("", f"{path.name} is not valid TOML: {err}") from None
        except RecursionError:  # the parser recurses once per nesting level
            key, line = deepest_key(text)
            raise SceneError(key, f"nested more than {MAX_DEPTH} levels deep ({path.name}, "
                             f"line {line})", hint="a scene table holds numbers, strings, "
                             "arrays of them and tables of settings") from None
        data.setdefault("name", path.stem)
        return cls.from_dict(data, overrides, registry, variants)

    @classmethod
    def from_dict(cls, data: dict, overrides=(), registry: Registry | None = None,
                  variants=()) -> Scene:
        """Build from a mapping of the TOML layout, after applying ``variants`` (names of its
        ``variants`` tables) and then ``overrides``."""
        registry = registry or get_registry()
        if not isinstance(data, dict):
            raise SceneError("", "a scene must be a table", value=data)
        depth, where = nesting_depth(data, MAX_DEPTH)
        if depth > MAX_DEPTH:
            raise SceneError(where, f"nested more than {MAX_DEPTH} levels deep",
                             hint="a scene table holds numbers, strings, arrays of them and "
                             "tables of settings")
        data, table = split_variants(copy.deepcopy(data))
        apply_variants(data, table, variants)
        if variants:
            data["name"] = "-".join([str(data.get("name", "scene")), *variants])
        for item in overrides:
            apply_override(data, item)
        allowed = {"name", "background", "bodies", "coupling", "time", "output", "limits"}
        for key in data:
            if key not in allowed:
                raise SceneError(key, "unknown key", hint=did_you_mean(key, allowed))
        if "time" not in data:
            raise SceneError("time", "required table is missing", hint="add [time] with end = ...")
        kwargs = {
            "name": convert(str, data.get("name", "scene"), "name"),
            "time": from_mapping(TimeConfig, data["time"], "time"),
            "output": from_mapping(OutputConfig, data.get("output", {}), "output"),
            "limits": from_mapping(LimitsConfig, data.get("limits", {}), "limits"),
            "source": data,
            "variants": tuple(table),
            "registry": registry,
        }
        if data.get("background") is not None:
            kwargs["background"] = ComponentSpec.resolve("background", data["background"],
                                                         "background", registry)
        if data.get("coupling") is not None:
            kwargs["coupling"] = ComponentSpec.resolve("coupling", data["coupling"], "coupling",
                                                       registry)
        bodies = data.get("bodies", [])
        if not isinstance(bodies, list):
            raise SceneError("bodies", "expected an array of tables ([[bodies]])", value=bodies)
        kwargs["bodies"] = tuple(_body(b, f"bodies[{i}]", registry) for i, b in enumerate(bodies))
        return cls(**kwargs)

    # -- checks across parts ------------------------------------------------------------------

    def validate(self, registry: Registry | None = None) -> None:
        """Check the scene whole; a Python-built scene is held to the same rules as a file.
        Components resolve through ``registry``, by default the scene's own (else the process
        registry)."""
        registry = registry or self.registry or get_registry()
        consistency.check_name(self.name, "name")
        for key, kind in (("background", "background"), ("coupling", "coupling")):
            spec = getattr(self, key)
            if spec is not None:
                ComponentSpec.resolve(kind, spec, key, registry)
        for i, body in enumerate(self.bodies):
            consistency.check_name(body.name, f"bodies[{i}].name")
            for key in ("solid", "material", "damage"):
                spec = getattr(body, key)
                if spec is not None:
                    ComponentSpec.resolve(KINDS_BY_KEY[key], spec, f"bodies[{i}].{key}",
                                          registry)
        for i, probe in enumerate(self.output.probes):
            consistency.check_name(probe.name, f"output.probes[{i}].name")
        names = [b.name for b in self.bodies]
        for i, name in enumerate(names):
            if names.index(name) != i:
                raise SceneError(f"bodies[{i}].name", "body names must be unique", value=name)
        if self.background is not None and self.bodies and self.coupling is None:
            raise SceneError("coupling", "a scene with a background and bodies needs a coupling",
                             hint="add [coupling] with type = 'strong' or 'penalty'")
        if self.background is None and not self.bodies:
            raise SceneError("background", "the scene is empty: give a [background] or "
                             "[[bodies]]")
        if self.coupling is not None and not (self.background is not None and self.bodies):
            raise SceneError("coupling", "a coupling needs both a background and a body",
                             value=self.coupling.type)
        if self.coupling is not None and getattr(self.coupling.config, "requires_damage", False):
            for i, body in enumerate(self.bodies):
                if body.damage is None:
                    raise SceneError(f"bodies[{i}].damage",
                                     f"coupling {self.coupling.type!r} weights by damage, but body "
                                     f"{body.name!r} has no damage model",
                                     hint="add [bodies.damage]")
        # a coupling's options that depend on [time] (the penalty's: on solid_substeps)
        check_substeps = (getattr(self.coupling.config, "check_substeps", None)
                          if self.coupling is not None else None)
        if check_substeps is not None:
            check_substeps(self.time.solid_substeps)
        consistency.check_inside(self)
        consistency.check_overlaps(self.bodies)
        consistency.check_times(self.time, self.output)
        consistency.check_steps(self.time, self.limits)
        consistency.check_memory(self)


def deepest_key(text: str) -> tuple[str, int]:
    """(top-level key, line number) where TOML text first nests past :data:`MAX_DEPTH`, by a
    scan of brackets outside strings and comments (for text too deep for the parser)."""
    depth, table, key, quote = 0, "", "", None
    for number, line in enumerate(text.splitlines(), start=1):
        head = line.split("=", 1)[0].strip()
        if depth == 0 and head.startswith("["):
            table = head.strip("[] ")
        elif depth == 0 and "=" in line and head and not head.startswith("#"):
            key = ".".join(p for p in (table, head.strip("\"'")) if p)
        for ch in line:
            if quote:
                quote = None if ch == quote else quote
            elif ch in "\"'":
                quote = ch
            elif ch == "#":
                break
            elif ch in "[{":
                depth += 1
                if depth > MAX_DEPTH:
                    return key, number
            elif ch in "]}":
                depth = max(depth - 1, 0)
        quote = None  # a one-line string ends with its line
    return key, 0


def _body(data, path: str, registry: Registry) -> BodySpec:
    if isinstance(data, BodySpec):
        return data
    if not isinstance(data, dict):
        raise SceneError(path, "expected a table", value=data)
    allowed = {"name", "solid", "material", "damage", "allow_overlap"}
    for key in data:
        if key not in allowed:
            raise SceneError(f"{path}.{key}", "unknown key", hint=did_you_mean(key, allowed))
    for key in ("name", "solid", "material"):
        if key not in data:
            raise SceneError(f"{path}.{key}", "required key is missing")
    damage = data.get("damage")
    return BodySpec(
        name=convert(str, data["name"], f"{path}.name"),
        solid=ComponentSpec.resolve("solid", data["solid"], f"{path}.solid", registry),
        material=ComponentSpec.resolve("material", data["material"], f"{path}.material", registry),
        damage=None if damage is None else ComponentSpec.resolve("damage", damage,
                                                                 f"{path}.damage", registry),
        allow_overlap=convert(bool, data.get("allow_overlap", False), f"{path}.allow_overlap"),
    )


#: the spellings of a boolean that ``--set`` reads besides TOML's ``true`` / ``false``: Python's
#: (benchmarks and users write ``False``) and any other case of the two words
BOOLEAN_WORDS = {"true": True, "false": False}


def parse_override(item: str) -> tuple[list[str], object]:
    """Split ``"a.b[0].c=value"`` into its key path and a TOML-typed value (strings may be bare;
    ``true`` / ``false`` in any case, ``True`` and ``False`` too, are booleans)."""
    if not isinstance(item, str) or "=" not in item:
        raise SceneError("--set", "expected dotted.key=value", value=item)
    key, raw = item.split("=", 1)
    key = key.strip().replace("[", ".").replace("]", "")
    parts = [p for p in key.split(".") if p]
    if not parts:
        raise SceneError("--set", "empty key", value=item)
    raw = raw.strip()
    if raw.lower() in BOOLEAN_WORDS:
        return parts, BOOLEAN_WORDS[raw.lower()]
    try:
        value = tomllib.loads(f"v = {raw}")["v"]
    except tomllib.TOMLDecodeError:
        value = raw
    return parts, value


def apply_override(data: dict, item: str) -> None:
    """Set one ``--set`` override in a raw scene mapping (bodies by index or by name)."""
    parts, value = parse_override(item)
    node = descend(data, parts[:-1])
    if isinstance(node, list):
        raise SceneError(".".join(parts), "cannot replace an array entry; set one of its keys")
    node[parts[-1]] = value
