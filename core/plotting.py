"""Figures of a run's time series (matplotlib, Agg backend, PNG files)."""

from __future__ import annotations

from pathlib import Path


def plot_run(run_dir) -> list[Path]:
    """One PNG per time-series column (against time) in ``RUN_DIR/figures``; returns the paths."""
    return plot_runs([run_dir], Path(run_dir) / "figures")


def plot_runs(run_dirs, out_dir) -> list[Path]:
    """One PNG per time-series column in ``out_dir``, one curve per run (labelled by its
    directory name) over the columns the runs share; returns the paths."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .outputs import read_series

    runs = {Path(d).name: read_series(Path(d)) for d in run_dirs}
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    columns = [c for c in next(iter(runs.values())) if all(c in s for s in runs.values())]
    for name in columns:
        if name in ("step", "time"):
            continue
        fig, ax = plt.subplots(figsize=(5, 3.2), dpi=120)
        for label, series in runs.items():
            ax.plot(series["time"] * 1e3, series[name], label=label)
        if len(runs) > 1:
            ax.legend(fontsize=7)
        ax.set_xlabel("time [ms]")
        ax.set_ylabel(name)
        ax.grid(alpha=0.3)
        fig.tight_layout()
        path = out / f"{name}.png"
        fig.savefig(path)
        plt.close(fig)
        paths.append(path)
    return paths
