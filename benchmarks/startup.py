"""Start-up cost: ``import blastfsi.core`` and ``blastfsi --help`` wall time (best of N runs).

Writes docs/benchmarks/startup.md. Run: ``python benchmarks/startup.py``. Importing the core
must compile no kernel and import no plugin; both commands must finish in under 1 s.
"""

from __future__ import annotations

import platform
import shutil
import subprocess
import sys
import time
from pathlib import Path

OUT = Path(__file__).resolve().parents[1] / "docs" / "benchmarks" / "startup.md"
REPEAT = 7


def best_of(cmd) -> float:
    times = []
    for _ in range(REPEAT):
        t0 = time.perf_counter()
        subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
        times.append(time.perf_counter() - t0)
    return min(times), sorted(times)[REPEAT // 2]


def main():
    cli = shutil.which("blastfsi") or "blastfsi"
    rows = []
    for label, cmd in [("python -c pass (interpreter alone)", [sys.executable, "-c", "pass"]),
                       ('python -c "import blastfsi.core"', [sys.executable, "-c",
                                                             "import blastfsi.core"]),
                       ("blastfsi --help", [cli, "--help"]),
                       ("blastfsi plugins (loads every plugin)", [cli, "plugins"])]:
        best, median = best_of(cmd)
        rows.append(f"| {label} | {best:.3f} | {median:.3f} |")
    text = f"""# Start-up time

Command: `python benchmarks/startup.py`; machine: {platform.machine()}, {platform.processor() or
'unknown CPU'}, Python {platform.python_version()}; best and median of {REPEAT} runs, wall seconds.

| command | best [s] | median [s] |
|---|---|---|
""" + "\n".join(rows) + "\n"
    OUT.write_text(text)
    print(text)


if __name__ == "__main__":
    main()
