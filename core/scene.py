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
"""

from __future__ import annotations

import copy
import tomllib
from pathlib import Path
from typing import Literal

import attrs
import numpy as np

from .config import convert, from_mapping, in_range, non_negative, positive
from .errors import SceneError, did_you_mean
from .keypaths import descend
from .registry import Registry, get_registry
from .variants import apply_variants, split_variants

KINDS_BY_KEY = {"background": "background", "solid": "solid", "material": "material",
                "damage": "damage", "coupling": "coupling"}


@attrs.frozen
class ComponentSpec:
    """A plugin component chosen by name with its (already validated) config object."""

    type: str
    config: object

    @classmethod
    def resolve(cls, kind: str, data, path: str, registry: Registry) -> ComponentSpec:
        """Build from a TOML table ``{type = "...", ...}`` or pass a ComponentSpec through."""
        if isinstance(data, ComponentSpec):
            comp = registry.get(kind, data.type, f"{path}.type")
            if not isinstance(data.config, comp.config):
                raise SceneError(path, f"config must be a {comp.config.__name__}",
                                 value=type(data.config).__name__)
            return data
        if not isinstance(data, dict):
            raise SceneError(path, f"expected a table with type = <{kind} name>", value=data)
        if "type" not in data:
            raise SceneError(f"{path}.type", "required key is missing",
                             hint=did_you_mean("", registry.names(kind)))
        name = data["type"]
        if not isinstance(name, str):
            raise SceneError(f"{path}.type", "expected a string", value=name)
        comp = registry.get(kind, name, f"{path}.type")
        rest = {k: v for k, v in data.items() if k != "type"}
        return cls(type=name, config=from_mapping(comp.config, rest, path))


@attrs.frozen
class BodySpec:
    """One foreground body: a solid plugin, its material and optional damage model."""

    name: str
    solid: ComponentSpec
    material: ComponentSpec
    damage: ComponentSpec | None = None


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
    max_steps: int | None = attrs.field(default=None, validator=positive,
                                        metadata={"doc": "stop after this many steps"})
    check_every: int = attrs.field(default=1, validator=positive,
                                   metadata={"doc": "steps between instability checks"})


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
    field_refinement: int = attrs.field(default=2, validator=positive,
                                        metadata={"doc": "evaluation points per element edge"})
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
class Scene:
    """A whole simulation, validated across its parts when constructed."""

    time: TimeConfig
    name: str = "scene"
    background: ComponentSpec | None = None
    bodies: tuple[BodySpec, ...] = ()
    coupling: ComponentSpec | None = None
    output: OutputConfig = OutputConfig()
    source: dict | None = attrs.field(default=None, eq=False, repr=False)
    variants: tuple[str, ...] = attrs.field(default=(), eq=False, repr=False,
                                            metadata={"doc": "variant names the file defines"})

    def __attrs_post_init__(self):
        self.validate()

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
        try:
            data = tomllib.loads(text)
        except tomllib.TOMLDecodeError as err:
            raise SceneError("", f"{path.name} is not valid TOML: {err}") from None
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
        data, table = split_variants(copy.deepcopy(data))
        apply_variants(data, table, variants)
        if variants:
            data["name"] = "-".join([str(data.get("name", "scene")), *variants])
        for item in overrides:
            apply_override(data, item)
        allowed = {"name", "background", "bodies", "coupling", "time", "output"}
        for key in data:
            if key not in allowed:
                raise SceneError(key, "unknown key", hint=did_you_mean(key, allowed))
        if "time" not in data:
            raise SceneError("time", "required table is missing", hint="add [time] with end = ...")
        kwargs = {
            "name": convert(str, data.get("name", "scene"), "name"),
            "time": from_mapping(TimeConfig, data["time"], "time"),
            "output": from_mapping(OutputConfig, data.get("output", {}), "output"),
            "source": data,
            "variants": tuple(table),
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
        names = [b.name for b in self.bodies]
        for i, name in enumerate(names):
            if names.index(name) != i:
                raise SceneError(f"bodies[{i}].name", "body names must be unique", value=name)
        if self.background is not None and self.bodies and self.coupling is None:
            raise SceneError("coupling", "a scene with a background and bodies needs a coupling",
                             hint="add [coupling] with type = 'strong' or 'penalty'")
        if self.background is None and not self.bodies:
            raise SceneError("", "the scene is empty: give a [background] or [[bodies]]")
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
        if self.background is not None and hasattr(self.background.config, "bounds"):
            lo, hi = (np.asarray(v, float) for v in self.background.config.bounds())
            for i, body in enumerate(self.bodies):
                if not hasattr(body.solid.config, "bounds"):
                    continue
                blo, bhi = (np.asarray(v, float) for v in body.solid.config.bounds())
                if np.any(blo < lo) or np.any(bhi > hi):
                    raise SceneError(f"bodies[{i}].solid", f"body {body.name!r} lies outside the "
                                     f"background domain {lo.tolist()}–{hi.tolist()}",
                                     value=[blo.tolist(), bhi.tolist()],
                                     hint="move the body or enlarge the domain")
        for i, probe in enumerate(self.output.probes):
            if self.background is None:
                raise SceneError(f"output.probes[{i}]", "field probes need a background",
                                 value=probe.name)
        if self.time.dt is not None and self.time.dt > self.time.end:
            raise SceneError("time.dt", "the time step exceeds the end time", value=self.time.dt)


def _body(data, path: str, registry: Registry) -> BodySpec:
    if isinstance(data, BodySpec):
        return data
    if not isinstance(data, dict):
        raise SceneError(path, "expected a table", value=data)
    allowed = {"name", "solid", "material", "damage"}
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
    )


def parse_override(item: str) -> tuple[list[str], object]:
    """Split ``"a.b[0].c=value"`` into its key path and a TOML-typed value (strings may be bare)."""
    if not isinstance(item, str) or "=" not in item:
        raise SceneError("--set", "expected dotted.key=value", value=item)
    key, raw = item.split("=", 1)
    key = key.strip().replace("[", ".").replace("]", "")
    parts = [p for p in key.split(".") if p]
    if not parts:
        raise SceneError("--set", "empty key", value=item)
    try:
        value = tomllib.loads(f"v = {raw.strip()}")["v"]
    except tomllib.TOMLDecodeError:
        value = raw.strip()
    return parts, value


def apply_override(data: dict, item: str) -> None:
    """Set one ``--set`` override in a raw scene mapping (bodies by index or by name)."""
    parts, value = parse_override(item)
    node = descend(data, parts[:-1])
    if isinstance(node, list):
        raise SceneError(".".join(parts), "cannot replace an array entry; set one of its keys")
    node[parts[-1]] = value
