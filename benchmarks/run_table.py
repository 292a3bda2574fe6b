"""The Markdown table the run-summary scripts print: one row per ``LABEL=RUN_DIR`` argument."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path


def print_run_table(columns: list[str], row: Callable[[str, Path], str], args: list[str]) -> None:
    """Print a header of ``columns`` and ``row(label, run_dir)`` for each ``LABEL=RUN_DIR``."""
    print("| " + " | ".join(columns) + " |")
    print("|" + "---|" * len(columns))
    for item in args:
        label, path = item.rsplit("=", 1)
        print(row(label, Path(path)))
