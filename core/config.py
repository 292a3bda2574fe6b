"""Build frozen attrs configuration objects from plain mappings (TOML tables), checked whole.

Every plugin describes its parameters as a frozen attrs class; :func:`from_mapping` turns a
mapping into it, answering unknown keys with "did you mean" and the allowed keys, wrong types and
out-of-range values with the dotted key path and the value. Supported field types: ``float``,
``int``, ``bool``, ``str``, ``typing.Literal[...]``, ``tuple[float, ...]`` and fixed tuples,
``X | None``, nested attrs classes, ``tuple[AttrsClass, ...]`` (arrays of tables), ``dict``
(passed through), callables (Python API only) and :class:`ComponentSpec` (a nested plugin
component such as a fluid's gas: a table ``{type = "...", ...}`` resolved through the registry,
the field's metadata naming its ``kind`` and optionally a ``default_type``).

Every number must be sane as well as finite: a float of magnitude above :data:`MAX_MAGNITUDE`
(1e308 as a radius) and an integer beyond :data:`MAX_INT` are refused with the key path, before
anything squares or counts with them. (Tiny magnitudes are legal: a coordinate of 1e-311 is
0; a spacing or step that small is refused by the size and step checks of the scene.)

Field metadata understood here: ``units`` and ``doc`` (shown by ``blastfsi plugins -v``),
``kind`` and ``default_type`` (ComponentSpec fields), ``absent`` (what a run stored before the
setting existed ran with, where its default changed that: :func:`holds_default`).
"""

from __future__ import annotations

import collections.abc
import functools
import math
import types
import typing

import attrs

from .errors import SceneError, did_you_mean

_NONE = type(None)

#: the largest magnitude a scene number may have: far above any SI value of a blast scene
#: (pressures ~1e10 Pa, moduli ~1e12 Pa), far below where a square or a cube overflows
MAX_MAGNITUDE = 1e30
#: the largest integer (it must fit numpy's int64)
MAX_INT = 2**62


def meta(doc: str, units: str | None = None, absent=None) -> dict:
    """Field metadata: ``attrs.field(metadata=meta("spacing h", "m"))``. ``absent``: for a
    setting whose default is not what the code did before the setting existed, that earlier
    value (a restart of a run stored without the key resumes only where the scene holds it:
    :func:`holds_default`)."""
    md = {"doc": doc}
    if units:
        md["units"] = units
    if absent is not None:
        md["absent"] = absent
    return md


@attrs.frozen
class ComponentSpec:
    """A plugin component chosen by name with its (already validated) config object.
    ``ComponentSpec(config)`` alone takes the name of the component whose config class it is."""

    type: str
    config: object = None

    def __attrs_post_init__(self):
        from .registry import get_registry

        if self.config is None and not isinstance(self.type, str):
            object.__setattr__(self, "config", self.type)
            object.__setattr__(self, "type", get_registry().name_of(self.config))
        get_registry().check_name(self.type, self.config)

    @classmethod
    def resolve(cls, kind: str, data, path: str, registry=None) -> ComponentSpec:
        """Build from a table ``{type = "...", ...}`` or pass a ComponentSpec through."""
        if registry is None:
            from .registry import get_registry

            registry = get_registry()
        if isinstance(data, ComponentSpec):
            comp = registry.get(kind, data.type, f"{path}.type")
            if not isinstance(data.config, comp.config):
                raise SceneError(path, f"config must be a {comp.config.__name__}",
                                 value=type(data.config).__name__)
            return data
        if not isinstance(data, collections.abc.Mapping):
            raise SceneError(path, f"expected a table with type = <{kind} name>", value=data)
        if "type" not in data:
            raise SceneError(_join(path, "type"), "required key is missing",
                             hint=did_you_mean("", registry.names(kind)))
        name = data["type"]
        if not isinstance(name, str):
            raise SceneError(_join(path, "type"), "expected a string", value=name)
        comp = registry.get(kind, name, _join(path, "type"))
        rest = {k: v for k, v in data.items() if k != "type"}
        return cls(type=name, config=from_mapping(comp.config, rest, path, registry))


def component_field(kind: str, default_type: str, doc: str):
    """An attrs field holding a nested :class:`ComponentSpec` of ``kind`` (default: the
    component ``default_type`` with its default config). A table given from Python is resolved
    through the process registry, so a config built by hand is checked as one read from TOML."""

    def to_spec(value):
        if isinstance(value, ComponentSpec):  # resolved where it was made (maybe elsewhere
            return value                      # than the process registry)
        if isinstance(value, collections.abc.Mapping):
            value = {"type": default_type, **value}
        return ComponentSpec.resolve(kind, value, kind, None)

    return attrs.field(factory=lambda: to_spec({}), converter=to_spec, eq=True,
                       metadata={"kind": kind, "default_type": default_type, "doc": doc})


def positive(instance, attribute, value):
    """attrs validator: value > 0 (and finite)."""
    if value is None:
        return
    if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
        raise ValueError(f"{attribute.name} must be a positive finite number")


def non_negative(instance, attribute, value):
    """attrs validator: value >= 0 (and finite)."""
    if value is None:
        return
    if not (isinstance(value, (int, float)) and math.isfinite(value) and value >= 0):
        raise ValueError(f"{attribute.name} must be a non-negative finite number")


def in_range(lo, hi):
    """attrs validator factory: lo <= value <= hi."""

    def check(instance, attribute, value):
        if value is None:
            return
        if not (isinstance(value, (int, float)) and lo <= value <= hi):
            raise ValueError(f"{attribute.name} must lie in [{lo}, {hi}]")

    return check


def field_doc(cls) -> list[tuple[str, str, object, str]]:
    """(name, type, default, doc [units]) for each field of a config class."""
    rows = []
    for f in attrs.fields(cls):
        default = f.default if f.default is not attrs.NOTHING else "(required)"
        if isinstance(default, attrs.Factory):  # type: ignore[arg-type]
            default = default.factory()
        doc = f.metadata.get("doc", "")
        if "units" in f.metadata:
            doc += f" [{f.metadata['units']}]"
        rows.append((f.name, _type_name(f.type), default, doc))
    return rows


def _type_name(tp) -> str:
    return getattr(tp, "__name__", None) or str(tp).replace("typing.", "")


def from_mapping(cls, data, path: str = "", registry=None):
    """Build the attrs class ``cls`` from ``data`` (a mapping), validating every key.

    ``registry`` resolves nested components (default: the process registry)."""
    if attrs.has(type(data)) and isinstance(data, cls):
        return data
    if not isinstance(data, collections.abc.Mapping):
        raise SceneError(path, f"expected a table of {cls.__name__} settings", value=data)
    hints = _type_hints(cls)
    fields = {f.name: f for f in attrs.fields(cls) if f.init}
    unknown = [k for k in data if k not in fields]
    if unknown:
        key = unknown[0]
        raise SceneError(_join(path, key), "unknown key", hint=did_you_mean(key, fields))
    kwargs = {}
    for name, f in fields.items():
        if name in data:
            kwargs[name] = _field_value(f, hints.get(name, f.type), data[name],
                                        _join(path, name), registry)
        elif f.default is attrs.NOTHING:
            raise SceneError(_join(path, name), "required key is missing",
                             hint=f"add {name} = ... to the table")
    try:
        return cls(**kwargs)
    except SceneError as err:  # raised by the class with a path relative to its table
        raise err.under(path) from None
    except (ValueError, TypeError, OverflowError) as err:
        raise SceneError(path or cls.__name__, str(err)) from None


def _field_value(f, tp, value, path: str, registry):
    if tp is ComponentSpec:
        if isinstance(value, collections.abc.Mapping) and "default_type" in f.metadata:
            value = {"type": f.metadata["default_type"], **value}
        return ComponentSpec.resolve(f.metadata["kind"], value, path, registry)
    return convert(tp, value, path, registry)


@functools.cache
def _type_hints(cls) -> dict:
    """The resolved annotations of a config class (resolving them costs more than checking
    a whole table, and a class does not change)."""
    return typing.get_type_hints(cls)


def _join(path: str, key) -> str:
    if isinstance(key, int):
        return f"{path}[{key}]"
    return f"{path}.{key}" if path else str(key)


def convert(tp, value, path: str, registry=None):
    """Convert ``value`` to the annotated type ``tp`` or raise SceneError at ``path``."""
    origin = typing.get_origin(tp)
    args = typing.get_args(tp)
    if tp is typing.Any or tp is object:
        return value
    if origin in (typing.Union, types.UnionType):
        if value is None and _NONE in args:
            return None
        errors = []
        for arg in args:
            if arg is _NONE:
                continue
            try:
                return convert(arg, value, path, registry)
            except SceneError as err:
                errors.append(err)
        raise errors[0]
    if origin is typing.Literal:
        if value not in args:
            raise SceneError(path, "not an allowed choice", value=value,
                             hint=did_you_mean(value, args))
        return value
    if origin is collections.abc.Callable or tp is collections.abc.Callable:
        if not callable(value):
            raise SceneError(path, "expected a callable (Python API only)", value=value)
        return value
    if origin is tuple:
        if not isinstance(value, (list, tuple)):
            raise SceneError(path, "expected an array", value=value)
        if len(args) == 2 and args[1] is Ellipsis:
            return tuple(convert(args[0], v, _join(path, i), registry)
                         for i, v in enumerate(value))
        if len(value) != len(args):
            raise SceneError(path, f"expected an array of {len(args)} entries", value=value)
        return tuple(convert(a, v, _join(path, i), registry)
                     for i, (a, v) in enumerate(zip(args, value)))
    if origin is dict or tp is dict:
        if not isinstance(value, collections.abc.Mapping):
            raise SceneError(path, "expected a table", value=value)
        return dict(value)
    if isinstance(tp, type) and attrs.has(tp):
        return from_mapping(tp, value, path, registry)
    if tp is bool:
        if not isinstance(value, bool):
            raise SceneError(path, "expected true or false", value=value,
                             hint="a scene file writes true or false; --set also takes True "
                                  "or False")
        return value
    if tp is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise SceneError(path, "expected an integer", value=value)
        if abs(value) > MAX_INT:
            raise SceneError(path, f"integer beyond the sane range ±{MAX_INT:.3g}", value=value)
        return value
    if tp is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise SceneError(path, "expected a number", value=value)
        try:
            value = float(value)
        except OverflowError:  # an integer too large for a float
            raise SceneError(path, "expected a finite number", value=value) from None
        if not math.isfinite(value):
            raise SceneError(path, "expected a finite number", value=value)
        if abs(value) > MAX_MAGNITUDE:
            raise SceneError(path, f"magnitude beyond the sane range ±{MAX_MAGNITUDE:g}",
                             value=value)
        return value
    if tp is str:
        if not isinstance(value, str):
            raise SceneError(path, "expected a string", value=value)
        return value
    if isinstance(tp, type) and isinstance(value, tp):
        return value
    raise SceneError(path, f"cannot convert to {_type_name(tp)}", value=value)


def to_mapping(obj) -> dict:
    """The inverse of :func:`from_mapping` for writing resolved scenes (callables become names;
    fields with ``resolved = False`` in their metadata, such as a scene's registry, are left
    out; a nested component is written as its scene table, ``{type = ..., keys...}``)."""
    out = {}
    for f in attrs.fields(type(obj)):
        value = getattr(obj, f.name)
        if not f.metadata.get("resolved", True):
            continue
        if "kind" in f.metadata and isinstance(value, ComponentSpec):  # as the table reads
            out[f.name] = {"type": value.type, **to_mapping(value.config)}
        else:
            out[f.name] = _plain(value)
    return out


def _plain(value):
    if attrs.has(type(value)):
        return to_mapping(value)
    if isinstance(value, tuple | list):
        return [_plain(v) for v in value]
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if callable(value):
        return f"<python: {getattr(value, '__qualname__', repr(value))}>"
    return value


def holds_default(obj, key: str) -> bool:
    """Whether the dotted scene key ``key`` (as :func:`blastfsi.core.rundir` flattens a resolved
    scene: component keys beside their ``type``, bodies by name) names a field of ``obj`` that
    holds its declared default. A restart uses it to accept a setting added to the code after
    the run was stored: a scene that does not set it means its default, or the value the field's
    ``absent`` metadata names where the default changed what the code does (:func:`meta`)."""
    *path, name = key.split(".")
    for part in path:
        obj = _scene_child(obj, part)
        if obj is None:
            return False
    if isinstance(obj, ComponentSpec):
        obj = obj.config
    if not attrs.has(type(obj)):
        return False
    field = getattr(attrs.fields(type(obj)), name, None)
    if field is None or field.default is attrs.NOTHING:
        return False
    default = field.default
    if isinstance(default, attrs.Factory):
        if default.takes_self:
            return False
        default = default.factory()
    return getattr(obj, name) == field.metadata.get("absent", default)


def _scene_child(obj, part: str):
    if isinstance(obj, ComponentSpec):
        obj = obj.config
    if isinstance(obj, tuple | list):
        named = [item for item in obj if attrs.has(type(item))
                 and "name" in attrs.fields_dict(type(item)) and item.name == part]
        if named:
            return named[0]
        return obj[int(part)] if part.isdigit() and int(part) < len(obj) else None
    if attrs.has(type(obj)):
        return getattr(obj, part, None)
    return None
