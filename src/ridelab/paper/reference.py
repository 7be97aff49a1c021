"""The seed paper's published numbers (``reference.toml``), loaded with their provenance."""

from __future__ import annotations

import tomllib
from dataclasses import dataclass
from functools import lru_cache
from importlib import resources


@dataclass(frozen=True)
class PaperValue:
    """One published number, in ridelab's SI signal unit, with where it comes from."""

    key: str
    value_si: float
    printed: float
    printed_unit: str
    source: str


@lru_cache(maxsize=1)
def reference_data() -> dict:
    text = resources.files("ridelab.paper").joinpath("reference.toml").read_text("utf-8")
    return tomllib.loads(text)


def table4(column: str = "passive", statistic: str = "rms") -> dict[str, PaperValue]:
    """Table 4 of the paper: ``column`` in l2_active | passive | lqg, ``statistic`` rms | mean."""
    t4 = reference_data()["table4"]
    if column not in t4["columns"]:
        raise ValueError(f"column must be one of {t4['columns']}, got {column!r}")
    out = {}
    for key, row in t4["rows"].items():
        printed = float(row[statistic][column])
        out[key] = PaperValue(key, printed * float(row["si_factor"]), printed, row["unit"],
                              f"{t4['source']}; column {column}, {statistic}")
    return out
