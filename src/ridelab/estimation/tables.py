"""The seed paper's Tables 5-7 re-done over seeds, and KF-vs-AKF comparisons per scenario.

Definitions.

* **Bias** (Tables 6-7): the paper's "bias" is the per-sample absolute deviation
  |estimate[k] - truth[k]| (its Figure 16 plots it against time; Table 6's "observed bias"
  of the raw sensor is ~0.8 sigma, the mean absolute value of Gaussian noise). "Mean" and
  "Max" are its mean and maximum over the record. It is a mean absolute error, not a
  statistical bias (the signed mean error is ~0 for every filter here). The max grows with
  the record length (here ``duration_s``, default 100 s; the paper does not state its own).
* **J** (eq 95, Table 5): J = (1/22) sum_i Mean|Delta_i^AKF| / Mean|Delta_i^KF| over the 22
  states of the minimal Padé model (wheel, seat, driver and body displacements and rates,
  the two road states, the two Padé states); eq (95) prints the sum, which is ~22 for equal
  filters while Table 5 shows J ~ 1, so the table must be the mean. J < 1: the AKF is better.

Every number is given per seed and as mean and standard deviation over the seeds, next to
the paper's value (``paper_tables.toml``).
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass, field
from importlib import resources
from typing import Any, Sequence

import numpy as np

from ..errors import ParameterError
from ..models import signals as S
from .adaptive import SageHusaFilter
from .kalman import KalmanFilter, run_engine
from .model import EstimationModel, closed_loop_model, simulate_truth
from .scenarios import Scenario, scenario as get_scenario

#: Table 7 signals, in the paper's row order.
TABLE7_SIGNALS: tuple[str, ...] = ("head_acc_m_s2", "chest_acc_m_s2", "waist_acc_m_s2",
                                   "hip_acc_m_s2", "pitch_acc_rad_s2")
#: The paper's forgetting-factor grid of Table 5.
PAPER_FORGETTING_GRID = tuple(np.round(np.arange(0.80, 0.995, 0.01), 2))


def paper_tables() -> dict[str, Any]:
    """The paper's Tables 5-7 as data, with source and units (``paper_tables.toml``)."""
    text = resources.files("ridelab.estimation").joinpath("paper_tables.toml").read_text("utf-8")
    return tomllib.loads(text)


def _seeds(seeds) -> list[int]:
    if isinstance(seeds, (int, np.integer)) and not isinstance(seeds, bool):
        if seeds < 1:
            raise ParameterError("estimation tables", "seeds", "a count >= 1 or a list of seeds",
                                 seeds)
        return list(range(int(seeds)))
    out = [int(s) for s in seeds]
    if not out or len(set(out)) != len(out) or min(out) < 0:
        raise ParameterError("estimation tables", "seeds", "distinct non-negative integers", seeds)
    return out


@dataclass
class ScenarioRun:
    """Truth, measurements and filter estimates of one scenario over seeds."""

    model: EstimationModel
    scenario: Scenario
    seeds: list[int]
    X: np.ndarray
    Z_true: np.ndarray
    Z: np.ndarray
    estimates: dict[str, np.ndarray]
    results: dict[str, Any] = field(default_factory=dict)

    def signal(self, name: str, which: str = "truth") -> np.ndarray:
        """A named output (plant output or measurement) of the truth or of an estimate."""
        X = self.X if which == "truth" else self.estimates[which]
        C, _ = self.model.output_rows([name])
        return X @ C[0]

    def abs_error(self, name: str, which: str, window: slice = slice(None)) -> np.ndarray:
        """|estimate - truth| (n_seeds, n_steps) of a named signal; ``which="observed"`` is
        the raw measurement (measured signals only)."""
        truth = self.signal(name)
        if which == "observed":
            est = self.Z[:, :, S.MEASUREMENTS.index(name)]
        else:
            est = self.signal(name, which)
        return np.abs(est - truth)[:, window]

    def state_error_means(self, which: str, window: slice = slice(None)) -> np.ndarray:
        """Mean |xhat - x| per seed and state (n_seeds, n)."""
        return np.abs(self.estimates[which] - self.X)[:, window].mean(axis=1)


def run_scenario(plant, controller=None, scenario: str | Scenario = "nominal",
                 filters: dict[str, KalmanFilter] | None = None, seeds=5,
                 duration_s: float = 100.0, sensor_noise="realistic",
                 dt_s: float = 0.01) -> ScenarioRun:
    """Simulate the closed loop of the paper's Tables 5-7 (full-state feedback, eq 76) and
    filter its noisy measurements with each filter (default: KF and AKF b = 0.98).

    Each filter is given the scenario's assumed R (its ``R`` field is overridden unless set).
    """
    sc = get_scenario(scenario) if isinstance(scenario, str) else scenario
    seeds = _seeds(seeds)
    model = closed_loop_model(plant, controller, dt_s, sensor_noise)
    N = int(round(duration_s / dt_s))
    X = simulate_truth(model, N, seeds)
    Z_true = X @ model.H.T
    sigma = np.sqrt(np.diag(model.R))
    Z = sc.measurements(Z_true, sigma, seeds)
    fmodel = model.with_R(sc.assumed_R(model.R))
    filters = filters or {"kf": KalmanFilter(), "akf": SageHusaFilter()}
    est, res = {}, {}
    for name, f in filters.items():
        r = f.run(fmodel, Z)
        est[name], res[name] = r.x_post, r
    return ScenarioRun(model, sc, seeds, X, Z_true, Z, est, res)


def _ms(a: np.ndarray) -> dict[str, Any]:
    a = np.asarray(a, float)
    return {"mean": float(a.mean()), "std": float(a.std(ddof=1)) if a.size > 1 else 0.0,
            "per_seed": [float(v) for v in a]}


def bias_table(run: ScenarioRun, signals: Sequence[str], which: Sequence[str],
               window: slice = slice(None)) -> dict[str, dict[str, Any]]:
    """Mean and max of |estimate - truth| over the record per signal and estimate, each as
    mean/std over seeds [SI units of the signal]."""
    out: dict[str, dict[str, Any]] = {}
    for name in signals:
        row = {}
        for w in which:
            err = run.abs_error(name, w, window)
            row[w] = {"mean": _ms(err.mean(axis=1)), "max": _ms(err.max(axis=1))}
        out[name] = row
    return out


def _bias_report(table: str, signals, which, plant, controller, seeds, duration_s,
                 sensor_noise, scenario) -> dict[str, Any]:
    run = run_scenario(plant, controller, scenario, seeds=seeds, duration_s=duration_s,
                       sensor_noise=sensor_noise)
    return {"scenario": run.scenario.name, "sensor_noise": run.model.meta["sensor_grade"],
            "seeds": run.seeds, "duration_s": duration_s,
            "rows": bias_table(run, signals, which), "paper": paper_tables()[table]}


def table6(plant, controller=None, seeds=5, duration_s: float = 100.0,
           sensor_noise="paper_inferred", scenario="nominal") -> dict[str, Any]:
    """Table 6: bias of the raw observation, KF and AKF (b = 0.98) for the 6 measurements."""
    return _bias_report("table6", S.MEASUREMENTS, ("observed", "kf", "akf"), plant, controller,
                        seeds, duration_s, sensor_noise, scenario)


def table7(plant, controller=None, seeds=5, duration_s: float = 100.0,
           sensor_noise="paper_inferred", scenario="nominal") -> dict[str, Any]:
    """Table 7: KF and AKF bias of head, chest, waist, hip and pitch acceleration."""
    return _bias_report("table7", TABLE7_SIGNALS, ("kf", "akf"), plant, controller, seeds,
                        duration_s, sensor_noise, scenario)


def forgetting_search(plant, controller=None, grid: Sequence[float] = PAPER_FORGETTING_GRID,
                      seeds=5, duration_s: float = 100.0, sensor_noise="paper_inferred",
                      scenario="nominal", estimate_mean: bool = False,
                      structure: str = "diagonal") -> dict[str, Any]:
    """Table 5: J(b) of eq (95) (mean over the 22 states) for each b, mean/std over seeds.

    All b values run in one batch (one row per seed and b). Returns the grid, J per b, the
    best b, the guard counts and the paper's Table 5."""
    grid = [float(b) for b in grid]
    if not grid or not all(0 < b < 1 for b in grid):
        raise ParameterError("forgetting_search", "grid", "numbers b with 0 < b < 1", grid)
    run = run_scenario(plant, controller, scenario, filters={"kf": KalmanFilter()},
                       seeds=seeds, duration_s=duration_s, sensor_noise=sensor_noise)
    fmodel = run.model.with_R(run.scenario.assumed_R(run.model.R))
    ns, nb = len(run.seeds), len(grid)
    Zb = np.repeat(run.Z[None], nb, axis=0).reshape(nb * ns, *run.Z.shape[1:])
    bs = np.repeat(np.array(grid), ns)
    akf = SageHusaFilter(estimate_mean=estimate_mean, structure=structure)
    res = run_engine(akf.start(fmodel, nb * ns, forgetting_per_seed=bs), Zb, name="akf")
    Xb = res.x_post.reshape(nb, ns, *res.x_post.shape[1:])
    kf_err = run.state_error_means("kf")                                # (ns, n)
    rows = []
    for j, b in enumerate(grid):
        akf_err = np.abs(Xb[j] - run.X).mean(axis=1)                    # (ns, n)
        J = (akf_err / kf_err).mean(axis=1)                             # eq (95), mean
        guard = res.guard_count.reshape(nb, ns, -1)[j].sum(axis=1)
        rows.append({"b": b, "J": _ms(J), "guard_count_per_seed": [int(g) for g in guard]})
    best = min(rows, key=lambda r: r["J"]["mean"])
    return {"scenario": run.scenario.name, "sensor_noise": run.model.meta["sensor_grade"],
            "seeds": run.seeds, "duration_s": duration_s, "estimate_mean": estimate_mean,
            "structure": structure, "states": list(run.model.state_names),
            "J_definition": "mean over the 22 states of Mean|AKF error| / Mean|KF error|",
            "rows": rows, "best_b": best["b"], "paper": paper_tables()["table5"]}


def compare_filters(plant, controller=None, scenario="nominal", seeds=5,
                    duration_s: float = 30.0, sensor_noise="realistic",
                    window: str = "all", filters=None) -> dict[str, Any]:
    """Mean |error| of each filter on the measured and Table 7 signals, and J over states;
    ``window``: "all", "first_half" or "second_half" of the record. Ratios akf/kf per seed."""
    run = run_scenario(plant, controller, scenario, filters=filters, seeds=seeds,
                       duration_s=duration_s, sensor_noise=sensor_noise)
    N = run.X.shape[1]
    w = {"all": slice(None), "first_half": slice(0, N // 2),
         "second_half": slice(N // 2, None)}.get(window)
    if w is None:
        raise ParameterError("compare_filters", "window", "all, first_half or second_half",
                             window)
    names = list(run.estimates)
    errs = {f: run.state_error_means(f, w) for f in names}
    out = {"scenario": run.scenario.name, "window": window, "seeds": run.seeds,
           "J_vs_kf": {}, "signals": {}}
    for f in names:
        out["J_vs_kf"][f] = _ms((errs[f] / errs["kf"]).mean(axis=1)) if "kf" in errs else None
    for sig in S.MEASUREMENTS + TABLE7_SIGNALS:
        out["signals"][sig] = {f: _ms(run.abs_error(sig, f, w).mean(axis=1)) for f in names}
    out["guard_count"] = {f: int(run.results[f].guard_count.sum()) for f in names}
    out["rejections"] = {f: int(run.results[f].rejections.sum()) for f in names}
    return out


__all__ = ["ScenarioRun", "run_scenario", "bias_table", "table6", "table7",
           "forgetting_search", "compare_filters", "paper_tables", "TABLE7_SIGNALS",
           "PAPER_FORGETTING_GRID"]
