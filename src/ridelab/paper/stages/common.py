"""Helpers shared by the stages."""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from ...models.signals import unit_of
from ..report import PAPER_DT_S, PAPER_DURATION_S  # noqa: F401 - re-exported

#: Saved figure resolution [dots per inch]; small enough to keep report.html light.
FIG_DPI = 80


def display(signal: str) -> tuple[float, str]:
    """(factor, unit) for tables: displacements in mm (as the paper prints), else SI."""
    u = unit_of(signal)
    return (1e3, "mm") if u == "m" else (1.0, u)


def write_csv(df: pd.DataFrame, out_dir: Path, name: str) -> Path:
    p = Path(out_dir) / "tables" / name
    p.parent.mkdir(parents=True, exist_ok=True)
    df.to_csv(p, index=False)
    return p


def save_figure(fig, out_dir: Path, name: str) -> str:
    """Save ``fig`` as figures/<name>.png and close it; returns the relative path."""
    import matplotlib.pyplot as plt
    rel = f"figures/{name}.png"
    p = Path(out_dir) / rel
    p.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(p, dpi=FIG_DPI, bbox_inches="tight")
    plt.close(fig)
    return rel


def pct_reduction(ours: float, reference: float) -> float:
    """(reference - ours) / reference * 100: the paper's "reduced by x %" [%]."""
    return (reference - ours) / reference * 100.0 if reference else float("nan")
