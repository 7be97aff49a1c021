"""``ridelab reproduce``: the paper's tables beside ridelab's, and where they differ.

The report folder holds ``report.md``, ``summary.json`` (every paper number as an entry with
paper, ridelab, unit, ratio, verdict) and ``tables/*.csv``. Stages run in order; each records
its wall time, and a failed or interrupted stage leaves the earlier stages' files written.
"""

from __future__ import annotations

import json
import os
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import pandas as pd

from .._version import __version__
from ..analysis import stationary_rms
from ..analysis.statistics import mean_standard_error, rms_standard_error
from ..analysis.structure import structure_report
from ..controllers import Passive
from ..models import driver_seat_half_car
from ..models.signals import SIGNAL_DESCRIPTIONS, TABLE4_INDICES, unit_of
from ..params import Parameters, paper_parameters
from .reference import reference_data, table4
from .verdict import CLOSE_RTOL, N_SIGMA, entry, printed_half_unit

#: What the report does not contain yet, and where it will come from.
NOT_BUILT_YET = [
    "Table 4, L2 driver-seat active and LQG columns (controllers: L2-gain and LQG designs)",
    "gamma_min beside 13.686, actuator forces, powers and drive currents (controllers, energy)",
    "the GA-tuned design as a fourth column (tuning)",
    "Tables 5-7: forgetting-factor search and filter biases (estimation)",
    "ISO 2631 weighted acceleration and comfort class, figures, HTML report (evaluation)",
]

PAPER_DURATION_S = 100.0   # the paper's simulations: 100 s at 0.01 s (Figures 7-10, 13-16)
PAPER_DT_S = 0.01


@dataclass
class Report:
    out_dir: Path
    entries: list = field(default_factory=list)
    sections: list = field(default_factory=list)
    stages: list = field(default_factory=list)

    def write(self) -> None:
        """Write what exists so far (called after every stage: nothing is lost)."""
        self.out_dir.mkdir(parents=True, exist_ok=True)
        summary = {"ridelab_version": __version__, "stages": self.stages,
                   "verdict_rule": (f"reproduced: |ridelab - paper| <= {N_SIGMA:g} x statistical "
                                    f"standard error of a {PAPER_DURATION_S:g} s record + half a "
                                    f"printed digit; close: within {CLOSE_RTOL:.0%}; "
                                    "differs: otherwise"),
                   "entries": self.entries}
        _atomic_write(self.out_dir / "summary.json", json.dumps(summary, indent=2))
        lines = ["# ridelab reproduction of Yang et al. (2021)", "",
                 f"ridelab {__version__}. Stages and their wall time:", ""]
        lines += [f"- {s['name']}: {s['seconds']:.2f} s ({s['status']})" for s in self.stages]
        lines += [""]
        for title, body in self.sections:
            lines += [f"## {title}", "", body.rstrip(), ""]
        lines += ["## Not built yet", "",
                  "These parts of the paper are not reproduced by this version of ridelab:", ""]
        lines += [f"- {item}" for item in NOT_BUILT_YET] + [""]
        _atomic_write(self.out_dir / "report.md", "\n".join(lines))


def _atomic_write(path: Path, text: str) -> None:
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(text, encoding="utf-8")
    os.replace(tmp, path)


def _markdown_table(df: pd.DataFrame) -> str:
    cols = list(df.columns)
    out = ["| " + " | ".join(str(c) for c in cols) + " |",
           "|" + "|".join("---" for _ in cols) + "|"]
    for _, row in df.iterrows():
        cells = []
        for c in cols:
            v = row[c]
            cells.append(f"{v:.4g}" if isinstance(v, float) else str(v))
        out.append("| " + " | ".join(cells) + " |")
    return "\n".join(out)


def stage_passive(params: Parameters, report: Report) -> None:
    plant = driver_seat_half_car(params)
    closed = Passive().closed_loop(plant)
    rms = stationary_rms(closed, TABLE4_INDICES)
    se = rms_standard_error(closed, TABLE4_INDICES, PAPER_DURATION_S, PAPER_DT_S)
    exact = stationary_rms(Passive().closed_loop(driver_seat_half_car(params, "exact")),
                           TABLE4_INDICES)
    paper = table4("passive", "rms")
    rows = []
    for key in TABLE4_INDICES:
        pv = paper[key]
        rounding = printed_half_unit(pv.printed) * (pv.value_si / pv.printed)
        e = entry(f"table4.passive.rms.{key}", pv.value_si, rms[key], unit_of(key), se=se[key],
                  rounding=rounding, source=pv.source)
        report.entries.append(e)
        rows.append({"index": key, "description": SIGNAL_DESCRIPTIONS[key],
                     "unit": unit_of(key), "paper": pv.value_si, "ridelab_pade": rms[key],
                     "ratio": rms[key] / pv.value_si, "se_100s": se[key],
                     "verdict": e["verdict"], "ridelab_exact_delay": exact[key]})
    # Table 4 means: a zero-mean linear model driven by zero-mean noise has mean 0.
    paper_mean = table4("passive", "mean")
    se_mean = mean_standard_error(closed, TABLE4_INDICES, PAPER_DURATION_S, PAPER_DT_S)
    for key in TABLE4_INDICES:
        pv = paper_mean[key]
        report.entries.append(entry(
            f"table4.passive.mean.{key}", pv.value_si, 0.0, unit_of(key), se=se_mean[key],
            rounding=printed_half_unit(pv.printed) * (pv.value_si / pv.printed),
            source=pv.source,
            note="the stationary mean of a linear model driven by zero-mean noise is exactly 0; "
                 "the paper's |mean| of one 100 s record is judged against the standard error "
                 "of such a record's time average"))
    df = pd.DataFrame(rows)
    (report.out_dir / "tables").mkdir(parents=True, exist_ok=True)
    df.to_csv(report.out_dir / "tables" / "table4_passive.csv", index=False)
    n_rep = int((df["verdict"] == "reproduced").sum())
    body = (
        "Stationary RMS by the Lyapunov equation on the 22-state minimal model (Padé rear "
        "delay, as the paper), class B road (Gd(n0) = 64e-6 m^3 geometric mean), 20 m/s, "
        "unit-intensity road noise. `se_100s` is the statistical standard error of an RMS "
        "estimated from one 100 s record at 0.01 s, the paper's simulation length. "
        "`ridelab_exact_delay` replaces the Padé approximation with the exact rear delay.\n\n"
        + _markdown_table(df.drop(columns=["description"])) + "\n\n"
        f"{n_rep} of 12 passive RMS values reproduce within the paper's own sampling error; "
        "all 12 are within "
        f"{100 * (df['ratio'] - 1).abs().max():.0f} % (largest: "
        f"{df.loc[(df['ratio'] - 1).abs().idxmax(), 'index']}). The residual is systematic, not "
        "sampling noise: the paper's model or conventions differ from its printed equations "
        "somewhere we could not identify (the printed matrices are garbled).")
    report.sections.append(("Table 4, passive column", body))


def stage_structure(params: Parameters, report: Report) -> None:
    rep = structure_report(params)
    ref = reference_data()["structure"]
    rows = []
    for form, r in rep.items():
        d = r.to_dict()
        rows.append({"form": form, "states": d["n_states"], "ctrb_u": d["ctrb_u"],
                     "ctrb_w": d["ctrb_w"], "obsv": d["obsv"], "hidden_modes": d["hidden_modes"]})
    pf = rep["paper_form"]
    report.entries.append(entry("structure.obsv_rank", float(ref["obsv_rank_paper"]),
                                float(pf.obsv), "1", source=ref["source"],
                                note="observability from the 6 measurements, paper's 24-state form"))
    report.entries.append(entry("structure.ctrb_rank_road", float(ref["ctrb_rank_paper"]),
                                float(pf.ctrb_w), "1", source=ref["source"],
                                note="controllability from the road noise, paper's 24-state form"))
    df = pd.DataFrame(rows)
    df.to_csv(report.out_dir / "tables" / "structure.csv", index=False)
    body = (
        f"Modal (PBH) tests on a balanced model, tolerance {pf.tol:g} (see "
        "`ridelab.analysis.structure`).\n\n" + _markdown_table(df) + "\n\n"
        f"The paper claims rank(M) = {ref['obsv_rank_paper']} (observability) and rank(S) = "
        f"{ref['ctrb_rank_paper']} (controllability from the road noise). "
        + pf.explanation + " Beyond the hidden pair: the actuators cannot reach the four road "
        "and Padé states (18 of 22), and one of the two road-filter modes at -2 pi f0 is "
        "unreachable from the single road noise: front and rear filters are identical "
        "first-order lags, and a scalar input cannot drive two independent modes with the same "
        "eigenvalue (21 of 22).")
    report.sections.append(("Structure: controllability, observability, hidden modes", body))


STAGES: list[tuple[str, Callable[[Parameters, Report], None]]] = [
    ("passive Table 4", stage_passive),
    ("structure", stage_structure),
]


def reproduce(out_dir: str | os.PathLike = "ridelab-report", quick: bool = False,
              params: Parameters | None = None,
              progress: Callable[[str], None] | None = None) -> Report:
    """Run every built stage on the packaged defaults and write the report folder."""
    params = paper_parameters() if params is None else params
    report = Report(Path(out_dir))
    report.out_dir.mkdir(parents=True, exist_ok=True)
    (report.out_dir / "tables").mkdir(exist_ok=True)
    for name, fn in STAGES:
        if progress:
            progress(f"stage '{name}' ...")
        t0 = time.perf_counter()
        try:
            fn(params, report)
            status = "done"
        except KeyboardInterrupt:
            report.stages.append({"name": name, "seconds": time.perf_counter() - t0,
                                  "status": "interrupted"})
            report.write()
            raise
        report.stages.append({"name": name, "seconds": time.perf_counter() - t0,
                              "status": status})
        report.write()
    return report
