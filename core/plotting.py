"""Figures of a run's time series (matplotlib, Agg backend, PNG files)."""

from __future__ import annotations

from pathlib import Path


def plot_run(run_dir) -> list[Path]:
    """One PNG per time-series column (against time) in ``RUN_DIR/figures``; returns the paths."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .outputs import read_series

    run_dir = Path(run_dir)
    series = read_series(run_dir)
    out = run_dir / "figures"
    out.mkdir(exist_ok=True)
    paths = []
    t = series["time"]
    for name, values in series.items():
        if name in ("step", "time"):
            continue
        fig, ax = plt.subplots(figsize=(5, 3.2), dpi=120)
        ax.plot(t * 1e3, values)
        ax.set_xlabel("time [ms]")
        ax.set_ylabel(name)
        ax.grid(alpha=0.3)
        fig.tight_layout()
        path = out / f"{name}.png"
        fig.savefig(path)
        plt.close(fig)
        paths.append(path)
    return paths
