"""Fuzz: mutants of the shipped scenes under ``blastfsi check`` (issue #13, acceptance 1).

A seeded generator makes :data:`N_MUTANTS` mutants of examples/*.toml (type changes, deletions,
huge, negative, NaN and infinite numbers, strings, deep arrays, unknown keys, positions out of
the domain, overlapping bodies, bad names, bad output times, undecodable bytes, truncated
text, missing mesh files, bad variants and overrides) and checks each with the function the CLI
calls (:func:`blastfsi.tools.cli.check_scene`), in this process. Every refusal must be a
:class:`SceneError` naming a key path (file-level faults excepted: they have no key), every
check must end within :data:`CHECK_LIMIT_S`, and every accepted mutant must survive two steps of
a run in memory (a seeded sample by default, all of them under ``-m slow``). A few mutants go
through the real command line as well.
"""

import copy
import json
import math
import os
import random
import re
import signal
import subprocess
import sys
import tomllib
import traceback
from contextlib import contextmanager
from pathlib import Path

import attrs
import pytest

from blastfsi.core.errors import BlastFSIError, InstabilityError, SceneError
from blastfsi.core.scene import Scene
from blastfsi.core.simulation import Simulation
from blastfsi.tools.cli import check_scene

EXAMPLES = sorted((Path(__file__).resolve().parents[2] / "examples").glob("*.toml"))
SEED = 13            # the number: any fixed seed makes the same mutants
N_MUTANTS = 600      # the acceptance asks for at least 500
CHECK_LIMIT_S = 10   # a check of a shipped-size scene takes milliseconds: 10 s is a hang
RUN_LIMIT_S = 120    # two steps of the largest mutant (the 30x30 brittle cylinder) take seconds
RUN_SAMPLE = 6       # accepted mutants run two steps by default (all of them under -m slow)

#: faults of the file itself, before any key exists: their errors carry no key path
FILE_LEVEL = {"bytes", "truncate", "nest_text"}

#: replacement values by kind (numbers at and past every sane bound; strings that are paths)
NUMBERS = [0, -1, 1, 3, 10**6, 2**70, 0.0, -1.0, 0.5, 2.0, 1e9, -1e9, 1e30, 1e-30, 1e308,
           -1e308, 1e-300, math.nan, math.inf, -math.inf]
STRINGS = ["", "x", "ideal", "../../escape", "/abs/path", "a/b", "é", "x" * 300, "nan"]
NAMES = ["../..", "/tmp/abs", "a/b", "", " ", "x" * 300, "dot..dot", "tab\tname"]


# -- a small TOML writer (inline tables: enough for any scene mapping) -----------------------

def toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return "nan" if math.isnan(v) else ("inf" if v == math.inf else
                                            "-inf" if v == -math.inf else repr(v))
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, list):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{toml_key(k)} = {toml_value(x)}" for k, x in v.items()) + "}"
    if isinstance(v, DeepArray):
        return v.toml()
    raise TypeError(v)


def toml_key(k) -> str:
    return k if re.fullmatch(r"[A-Za-z0-9_-]+", str(k)) else json.dumps(str(k))


def to_toml(data: dict) -> str:
    return "".join(f"{toml_key(k)} = {toml_value(v)}\n" for k, v in data.items())


# -- mutations --------------------------------------------------------------------------------

def leaves(node, path=()):
    """Every (path, value) in a mapping, tables and arrays included."""
    items = node.items() if isinstance(node, dict) else enumerate(node)
    for k, v in items:
        yield path + (k,), v
        if isinstance(v, dict | list):
            yield from leaves(v, path + (k,))


def set_at(data, path, value):
    node = data
    for k in path[:-1]:
        node = node[k]
    node[path[-1]] = value


def delete_at(data, path):
    node = data
    for k in path[:-1]:
        node = node[k]
    del node[path[-1]]


@attrs.frozen
class DeepArray:
    """An array nested ``depth`` levels deep, written as text (no recursion to write it)."""

    depth: int

    def toml(self) -> str:
        return "[" * self.depth + "1.0" + "]" * self.depth


def mutate(rng: random.Random, data: dict, text: str):
    """One mutation: (kind, scene mapping or None, file text or None, variants, overrides)."""
    kind = rng.choice(["delete", "type", "number", "string", "nest", "unknown", "position",
                       "overlap", "name", "bytes", "truncate", "nest_text", "fields_at",
                       "time", "elements", "mesh", "variant", "override", "double"])
    paths = list(leaves(data))
    numeric = [(p, v) for p, v in paths if isinstance(v, int | float) and not isinstance(v, bool)]
    variants, overrides = [], []
    if kind == "delete":
        delete_at(data, rng.choice(paths)[0])
    elif kind == "type":
        set_at(data, rng.choice(paths)[0], rng.choice([True, "text", [1, 2], {"a": 1}, 7, 0.25]))
    elif kind == "number":
        set_at(data, rng.choice(numeric)[0], rng.choice(NUMBERS))
    elif kind == "string":
        set_at(data, rng.choice(paths)[0], rng.choice(STRINGS))
    elif kind == "nest":
        set_at(data, rng.choice(paths)[0], DeepArray(rng.choice([20, 200, 2000])))
    elif kind == "unknown":
        tables = [p for p, v in paths if isinstance(v, dict)] + [()]
        target = data
        for k in rng.choice(tables):
            target = target[k]
        target[rng.choice(["bogus", "tpye", "elemnts", "x"])] = 1
    elif kind == "position":
        points = [p for p, v in paths if p[-1] in ("center", "point", "lower", "upper")
                  and isinstance(v, list)]
        if points:
            p = rng.choice(points)
            shift = rng.choice([-10.0, 10.0, 1e6])
            node = data
            for k in p:
                node = node[k]
            set_at(data, p, [x + shift if isinstance(x, float | int) else x for x in node])
    elif kind == "overlap":
        if data.get("bodies"):
            twin = copy.deepcopy(data["bodies"][0])
            twin["name"] = "twin"
            data["bodies"].append(twin)
    elif kind == "name":
        where = rng.choice(["scene", "body", "probe"])
        if where == "body" and data.get("bodies"):
            data["bodies"][0]["name"] = rng.choice(NAMES)
        elif where == "probe" and data.get("output", {}).get("probes"):
            data["output"]["probes"][0]["name"] = rng.choice(NAMES)
        else:
            data["name"] = rng.choice(NAMES)
    elif kind == "bytes":
        at = rng.randrange(len(text))
        return kind, None, text.encode()[:at] + rng.choice([b"\xff", b"\xc3\x28", b"\x80\x80"]) \
            + text.encode()[at:], variants, overrides
    elif kind == "truncate":
        return kind, None, text[:rng.randrange(len(text))].encode(), variants, overrides
    elif kind == "nest_text":
        depth = rng.choice([100, 1000, 5000])
        return kind, None, (text + "\n[limits]\nx = " + "[" * depth + "]" * depth + "\n"
                            ).encode(), variants, overrides
    elif kind == "fields_at":
        data.setdefault("output", {})["fields_at"] = [rng.choice([-1.0, 1e9, 1e-3, 0.0])]
    elif kind == "time":
        data["time"][rng.choice(["end", "dt", "max_steps", "check_every"])] = rng.choice(
            [1e308, 1e30, 1e-300, 1e-12, -1.0, 0, 10**12])
    elif kind == "elements":
        if "background" in data:
            data["background"]["elements"] = rng.choice(
                [[1000000, 20], [1000000, 1000000], [1e6, 1e6], [0, 5], [3, 3], [2**40, 2]])
    elif kind == "mesh":
        if data.get("bodies"):
            data["bodies"][0]["solid"]["geometry"] = {"shape": "mesh",
                                                     "path": "no/such/mesh.msh"}
    elif kind == "variant":
        names = list(data.get("variants", {})) or ["none"]
        variants = [rng.choice(names + ["nosuch"])]
        if rng.random() < 0.5:
            return mutate(rng, data, text)[:3] + (variants, overrides)
    elif kind == "override":
        key = ".".join(str(k) for k in rng.choice(paths)[0] if not isinstance(k, int))
        overrides = [f"{key}={rng.choice(['1e308', '-1', 'nan', '[[1]]', 'text', '{a = 1}'])}"]
    elif kind == "double":
        for _ in range(2):
            kind2, data2, raw, variants, overrides = mutate(rng, data, text)
            if data2 is None:
                return kind2, None, raw, variants, overrides
        kind = "double:" + kind2
    return kind, data, None, variants, overrides


def mutants(n=N_MUTANTS, seed=SEED):
    rng = random.Random(seed)
    texts = {p.stem: p.read_text() for p in EXAMPLES}
    parsed = {stem: tomllib.loads(text) for stem, text in texts.items()}
    for i in range(n):
        stem = rng.choice(sorted(texts))
        data = copy.deepcopy(parsed[stem])
        kind, data, raw, variants, overrides = mutate(rng, data, texts[stem])
        if raw is None:
            data.setdefault("name", stem)
            raw = to_toml(data).encode()
        yield i, stem, kind, raw, variants, overrides


# -- the harness ------------------------------------------------------------------------------

class Hang(Exception):
    pass


@contextmanager
def time_limit(seconds):
    def on_alarm(signum, frame):
        raise Hang(f"no answer within {seconds} s")

    old = signal.signal(signal.SIGALRM, on_alarm)
    signal.alarm(seconds)
    try:
        yield
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, old)


def check_all(tmp_path):
    """Check every mutant; (accepted mutants, faults) where a fault is a traceback, a hang or
    an error without a key path."""
    accepted, faults = [], []
    for i, stem, kind, raw, variants, overrides in mutants():
        path = tmp_path / f"m{i:03d}_{stem}.toml"
        path.write_bytes(raw)
        try:
            with time_limit(CHECK_LIMIT_S):
                check_scene(path, overrides, variants)
        except SceneError as err:
            if not err.path and kind not in FILE_LEVEL:
                faults.append((i, kind, f"no key path: {err}"))
        except Hang as err:
            faults.append((i, kind, str(err)))
        except BlastFSIError as err:
            faults.append((i, kind, f"{type(err).__name__} is not a SceneError: {err}"))
        except Exception:  # a traceback: what the fuzz is here to find
            faults.append((i, kind, traceback.format_exc(limit=-3)))
        else:
            accepted.append((i, kind, path, variants, overrides))
    return accepted, faults


def two_steps(path, variants, overrides):
    """Build an accepted mutant and take two steps in memory."""
    scene = Scene.from_toml(path, overrides, variants=variants)
    scene = attrs.evolve(scene, time=attrs.evolve(scene.time, max_steps=2))
    Simulation(scene, write=False).run()


def run_accepted(accepted):
    faults = []
    for i, kind, path, variants, overrides in accepted:
        try:
            with time_limit(RUN_LIMIT_S):
                two_steps(path, variants, overrides)
        except InstabilityError:
            pass  # a valid scene may blow up; it says where and why
        except Exception:
            faults.append((i, kind, traceback.format_exc(limit=-3)))
    return faults


@pytest.fixture(scope="module")
def checked(tmp_path_factory):
    return check_all(tmp_path_factory.mktemp("mutants"))


def test_every_mutant_is_answered_with_a_keyed_scene_error(checked):
    accepted, faults = checked
    assert N_MUTANTS >= 500
    assert not faults, "\n\n".join(f"mutant {i} ({kind}): {msg}" for i, kind, msg in faults)
    # the generator must make real trouble: most mutants refused, some accepted
    assert 0 < len(accepted) < N_MUTANTS / 2, len(accepted)


def test_a_sample_of_accepted_mutants_runs_two_steps(checked):
    accepted, _ = checked
    sample = random.Random(SEED).sample(accepted, min(RUN_SAMPLE, len(accepted)))
    faults = run_accepted(sample)
    assert not faults, "\n\n".join(f"mutant {i} ({kind}): {msg}" for i, kind, msg in faults)


@pytest.mark.slow
def test_every_accepted_mutant_runs_two_steps(checked):
    faults = run_accepted(checked[0])
    assert not faults, "\n\n".join(f"mutant {i} ({kind}): {msg}" for i, kind, msg in faults)


@pytest.mark.parametrize("kind", ["bytes", "nest_text", "mesh", "elements", "position"])
def test_the_command_line_answers_in_one_line(tmp_path, kind):
    # the first mutant of each kind, through ``blastfsi check`` in a new process
    i, stem, _, raw, variants, overrides = next(m for m in mutants() if m[2] == kind)
    path = tmp_path / f"{kind}.toml"
    path.write_bytes(raw)
    args = [*(f"--variant={v}" for v in variants), *(f"--set={o}" for o in overrides)]
    out = subprocess.run([sys.executable, "-m", "blastfsi.tools.cli", "check", str(path), *args],
                         capture_output=True, text=True, timeout=120,
                         env=dict(os.environ, NUMBA_NUM_THREADS="1"))
    assert "Traceback" not in out.stderr, out.stderr
    if out.returncode:
        assert out.returncode == 2 and out.stderr.startswith("blastfsi: "), out.stderr
        assert out.stderr.count("\n") == 1, out.stderr
