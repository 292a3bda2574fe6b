"""Key paths into raw scene mappings: ``a.b[0].c`` or ``bodies.bar.solid`` (bodies by name)."""

from __future__ import annotations

from .errors import SceneError, did_you_mean


def descend(data: dict, parts: list[str], prefix: str = ""):
    """The table (or array) at key path ``parts``, creating missing tables on the way."""
    node = data
    for i, part in enumerate(parts):
        where = ".".join([prefix, *parts[: i + 1]] if prefix else parts[: i + 1])
        if isinstance(node, list):
            node = list_item(node, part, where)
        else:
            nxt = node.get(part)
            if nxt is None:
                nxt = node[part] = {}
            if not isinstance(nxt, dict | list):
                raise SceneError(where, "cannot set a key inside a value", value=nxt)
            node = nxt
    return node


def list_item(items: list, part: str, where: str):
    """The entry of an array of tables by index or by its ``name``."""
    if part.isdigit():
        idx = int(part)
        if idx >= len(items):
            raise SceneError(where, f"index out of range (there are {len(items)})", value=idx)
        return items[idx]
    for item in items:
        if isinstance(item, dict) and item.get("name") == part:
            return item
    names = [i.get("name") for i in items if isinstance(i, dict)]
    raise SceneError(where, "no entry with this name", value=part, hint=did_you_mean(part, names))


def nesting_depth(data, limit: int) -> tuple[int, str]:
    """(depth, key path) of the deepest table or array in ``data``, walked without recursion
    and given up just past ``limit`` (so a hostile value costs no more than that)."""
    deepest, where = 0, ""
    stack = [(data, 1, "")]
    while stack:
        node, depth, path = stack.pop()
        if depth > deepest:
            deepest, where = depth, path
            if depth > limit:
                break
        items = (node.items() if isinstance(node, dict)
                 else enumerate(node) if isinstance(node, list | tuple) else ())
        for key, value in items:
            if isinstance(value, dict | list | tuple):
                sub = f"{path}[{key}]" if isinstance(key, int) else (
                    f"{path}.{key}" if path else str(key))
                stack.append((value, depth + 1, sub))
    return deepest, where
