"""Table 4, passive column: Lyapunov RMS (Padé and exact rear delay) beside the paper."""

from __future__ import annotations

import pandas as pd

from ...analysis import stationary_rms
from ...analysis.statistics import mean_standard_error, rms_standard_error
from ...controllers import Passive
from ...models import driver_seat_half_car
from ...models.signals import SIGNAL_DESCRIPTIONS, TABLE4_INDICES, unit_of
from ..reference import table4
from ..verdict import entry, printed_half_unit
from .common import PAPER_DT_S, PAPER_DURATION_S, display, write_csv


def stage_passive(ctx, report) -> None:
    ctx.controllers["passive"] = Passive()
    closed = ctx.closed_loop("passive")
    rms = stationary_rms(closed, TABLE4_INDICES)
    se = rms_standard_error(closed, TABLE4_INDICES, PAPER_DURATION_S, PAPER_DT_S)
    exact = stationary_rms(Passive().closed_loop(driver_seat_half_car(ctx.params, "exact")),
                           TABLE4_INDICES)
    paper = table4("passive", "rms")
    rows = []
    for key in TABLE4_INDICES:
        pv = paper[key]
        rounding = printed_half_unit(pv.printed) * (pv.value_si / pv.printed)
        e = report.add(entry(f"table4.passive.rms.{key}", pv.value_si, rms[key], unit_of(key),
                             se=se[key], rounding=rounding, source=pv.source))
        f, u = display(key)
        rows.append({"index": key, "unit": u, "paper": pv.value_si * f,
                     "ridelab_pade": rms[key] * f, "ratio": rms[key] / pv.value_si,
                     "se_100s": se[key] * f, "verdict": e["verdict"],
                     "ridelab_exact_delay": exact[key] * f,
                     "exact/pade": exact[key] / rms[key]})
    paper_mean = table4("passive", "mean")
    se_mean = mean_standard_error(closed, TABLE4_INDICES, PAPER_DURATION_S, PAPER_DT_S)
    for key in TABLE4_INDICES:
        pv = paper_mean[key]
        report.add(entry(
            f"table4.passive.mean.{key}", pv.value_si, 0.0, unit_of(key), se=se_mean[key],
            rounding=printed_half_unit(pv.printed) * (pv.value_si / pv.printed),
            source=pv.source,
            note="the stationary mean of a linear model driven by zero-mean noise is exactly 0; "
                 "the paper's |mean| of one 100 s record is judged against the standard error "
                 "of such a record's time average"))
    df = pd.DataFrame(rows)
    write_csv(df, ctx.out_dir, "table4_passive.csv")
    n_rep = int((df["verdict"] == "reproduced").sum())
    worst = df.loc[(df["ratio"] - 1).abs().idxmax()]
    ctx.facts["passive"] = {"ratio_min": float(df["ratio"].min()),
                            "ratio_max": float(df["ratio"].max()), "n_reproduced": n_rep,
                            "pitch_exact_over_pade": float(
                                df.set_index("index").loc["pitch_acc_rad_s2", "exact/pade"]),
                            "exact_over_pade_range": (float(df["exact/pade"].min()),
                                                      float(df["exact/pade"].max()))}
    report.section("Table 4, passive column").text(
        "Stationary RMS by the Lyapunov equation on the 22-state minimal model (Padé rear "
        "delay, as the paper), class B road (Gd(n0) = 64e-6 m^3 geometric mean), 20 m/s, "
        "unit-intensity road noise. `se_100s` is the statistical standard error of an RMS "
        "estimated from one 100 s record at 0.01 s, the paper's simulation length. "
        "`ridelab_exact_delay` replaces the Padé approximation with the exact rear delay. "
        "Displacements in mm, as printed."
    ).table(df, "Table 4, passive column (descriptions: "
            + "; ".join(f"{k} = {SIGNAL_DESCRIPTIONS[k]}" for k in TABLE4_INDICES[:3])
            + "; ...)").text(
        f"{n_rep} of 12 passive RMS values reproduce within the paper's own sampling error; "
        f"all 12 are within {100 * (df['ratio'] - 1).abs().max():.0f} % (largest: "
        f"{worst['index']}, ratio {worst['ratio']:.3f}). The residual is systematic, not "
        "sampling noise: the paper's model or conventions differ from its printed equations "
        "somewhere we could not identify (the printed matrices are garbled).")
