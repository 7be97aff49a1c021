"""Scenario sweeps: road class x speed x controller, one tidy table.

Controllers (names): ``passive``; ``lqg`` (the driverless LQG baseline,
:class:`ridelab.controllers.LQGDesign`); ``l2_paper`` (L2 state feedback with the paper's rho);
``l2_tuned`` (L2 with a tuned rho, e.g. from a GA result). By default (``redesign=True``)
every controller is designed for each scenario's road (the same rho / LQG weights), because
the full-state L2 gain feeds back the road and Padé states, and the model's Padé states are
scaled by the road's shaping gain (``road_rear_m``' = g * pade_1 + ...), so one gain means a
different feedback on another road class or speed. ``redesign=False`` designs once on the
nominal ``params`` (the paper's class B at 20 m/s) and applies that gain everywhere (state
coordinates as the model defines them). With redesign, the L2 and passive RMS scale exactly
with sqrt(roughness) between classes (ratios to passive unchanged); the LQG does not (its
Kalman filter weighs road noise against fixed sensor noise).

The table has one row per (road class, speed, controller, signal): columns ``road_class``,
``speed_m_s``, ``controller``, ``signal``, ``unit``, ``rms``, ``passive_rms``,
``ratio_to_passive`` (None for the forces), ``three_sigma``, ``limit``, ``limit_passed``
(for the tyre forces: 3 sigma, the static load and whether it is reached), ``sampled_rms``
(with a controller period: the RMS with the force held, else None), ``status`` ("ok" or
the failure reason, then rms is NaN). Signals: the 12 Table 4 indices and both forces [SI],
then the cost of the comfort (:data:`COST_SIGNALS`): so a row of 5.7 kN RMS force sits beside
the rows that say the tyres lift off.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any, Callable, Sequence

import numpy as np

from ..errors import ParameterError
from ..models import signals as S
from ..params import ISO8608_CLASSES, Parameters, paper_parameters
from ._executors import Executor, SerialExecutor
from ._sweep_model import SweepInterrupted, evaluate_scenarios, run_model_sweep, signal_rows

CONTROLLERS = ("passive", "lqg", "l2_paper", "l2_tuned")
SIGNALS = S.TABLE4_INDICES + S.CONTROL_INPUTS
COLUMNS = ("road_class", "speed_m_s", "controller", "signal", "unit", "rms", "passive_rms",
           "ratio_to_passive", "three_sigma", "limit", "limit_passed", "sampled_rms", "status")
#: The cost rows after the signals (:func:`ridelab.analysis.ride_cost`): per axle the mean
#: actuator power [W] (its ``rms`` column holds the mean) and the dynamic tyre force [N] with
#: its 3-sigma value, the tyre's static load as its ``limit`` and whether 3 sigma reaches it
#: (the wheel lifts off).
COST_SIGNALS = ("mean_power_front_w", "mean_power_rear_w", "tyre_force_front_n",
                "tyre_force_rear_n")


def _design(name: str, params: Parameters, l2_weights: dict):
    """A picklable spec of the controller designed on ``params``: (kind, arrays); the L2
    names take their (rho, gamma tolerance) from ``l2_weights``
    (:func:`ridelab.tuning.resolve_controller`); a saved controller FILE is its own gain on
    every road (its vehicle must be ``params``' apart from the road, which the sweep sets)."""
    from ._resolve import resolve_controller
    if name not in CONTROLLERS:
        return _saved(name, params)
    rho, rtol = l2_weights.get(name, (None, None))
    c = resolve_controller("l2" if name in l2_weights else name, params, l2_weights=rho,
                           l2_rtol=rtol, owner="run_sweep", quiet_design=True).controller
    return _spec(c)


def _saved(path: str, params: Parameters):
    from ..controllers import describe_differences, parameter_differences, read_saved_controller
    from ..errors import PlantMismatchError
    saved = read_saved_controller(path)
    if saved.params is not None:
        diff = parameter_differences(saved.params, params, compare_road=False)
        if diff:
            raise PlantMismatchError("run_sweep", "controllers", f"a controller designed on "
                                     f"the sweep's vehicle ({path} differs: "
                                     f"{describe_differences(diff)})",
                                     {k: g for k, _, g in diff}, diff)
    return _spec(saved.controller)


def _spec(c):
    from ..controllers import OutputFeedback, Passive
    if isinstance(c, Passive):
        return ("passive", {})
    if isinstance(c, OutputFeedback):
        return ("output", {"Ac": np.asarray(c.Ac), "Bc": np.asarray(c.Bc),
                           "Cc": np.asarray(c.Cc), "Dc": np.asarray(c.Dc),
                           "measurement_names": c.measurement_names,
                           "controller_state_names": c.controller_state_names})
    return ("state", {"K": np.asarray(c.K), "state_names": c.state_names})


def _controller(spec):
    from ..controllers import OutputFeedback, Passive, StateFeedback
    kind, a = spec
    if kind == "passive":
        return Passive()
    if kind == "state":
        return StateFeedback(a["K"], a["state_names"])
    return OutputFeedback(a["Ac"], a["Bc"], a["Cc"], a["Dc"], a["measurement_names"],
                          a["controller_state_names"])


def _scenario(shared, chunk) -> list[list[dict[str, Any]]]:
    """Worker: evaluate every controller in each (class, speed) of ``chunk``."""
    from ..analysis import state_covariance, stationary_rms
    from ..controllers import Passive
    from ..models import driver_seat_half_car
    params, specs, names, redesign, l2_weights, sample_time_s = shared
    out = []
    for road_class, speed in chunk:
        p = params.replace_road(iso_class=road_class, speed_m_s=speed)
        plant = driver_seat_half_car(p, rear_delay="pade")
        passive_loop = Passive().closed_loop(plant)
        P0 = state_covariance(passive_loop)          # once per scenario, for every controller
        passive = stationary_rms(passive_loop, list(SIGNALS), P0)
        rows = []
        for name in names:
            status, rms, cost, held = "ok", None, {}, None
            try:
                spec = _design(name, p, l2_weights) if redesign and name not in specs \
                    else specs[name]
                controller = _controller(spec)
                loop = controller.closed_loop(plant)
                P = state_covariance(loop)
                rms = stationary_rms(loop, list(SIGNALS), P)
                cost = _cost_rows(plant, loop, passive_loop, P, P0)
                held = None if sample_time_s is None else _held(plant, controller,
                                                                sample_time_s)
            except Exception as err:  # noqa: BLE001 - a failed scenario is a row, not a crash
                status = f"{type(err).__name__}: {err}"[:200]
            base = {"road_class": road_class, "speed_m_s": float(speed), "controller": name}
            rows += signal_rows(base, SIGNALS, rms, passive, held, status)
            for sig in COST_SIGNALS:
                r = cost.get(sig)
                rows.append({**base, "signal": sig, "unit": S.unit_of(sig),
                             "rms": float("nan") if r is None else r.value,
                             "passive_rms": float("nan") if r is None else r.passive,
                             "ratio_to_passive": None if r is None else r.ratio,
                             "three_sigma": None if r is None else r.three_sigma,
                             "limit": None if r is None else r.limit,
                             "limit_passed": None if r is None or r.limit is None
                             else bool(r.exceeded), "sampled_rms": None, "status": status})
        out.append(rows)
    return out


def _held(plant, controller, sample_time_s: float) -> dict:
    """RMS of the signals with the controller run at ``sample_time_s`` (force held,
    measurements sampled; exact, over continuous time: :func:`ridelab.analysis.evaluate_sampled`)."""
    from ..analysis import evaluate_sampled
    from ..controllers import Passive
    if isinstance(controller, Passive):
        from ..analysis import stationary_rms
        return stationary_rms(controller.closed_loop(plant), list(SIGNALS))
    return dict(evaluate_sampled(plant, controller, sample_time_s,
                                 outputs=list(SIGNALS)).rms_intersample)


def _cost_rows(plant, loop, passive_loop, P, P0) -> dict:
    """The :data:`COST_SIGNALS` rows of :func:`ridelab.analysis.ride_cost`, by name (from the
    covariances the scenario already solved)."""
    from ..analysis import ride_cost
    cost = ride_cost(plant, loop, passive_loop, P=P, P_passive=P0)
    return {f"mean_power_{a}_w": cost.row("mean_power", a) for a in ("front", "rear")} | \
        {f"tyre_force_{a}_n": cost.row("tyre_force", a) for a in ("front", "rear")}


def run_sweep(road_classes: Sequence[str] = ("A", "B", "C"),
              speeds_m_s: Sequence[float] = (10.0, 20.0, 30.0),
              controllers: Sequence[str] = ("passive", "lqg", "l2_paper"),
              tuned_rho: Sequence[float] | None = None, params: Parameters | None = None,
              executor: Executor | None = None, redesign: bool = True,
              paper_rho: Sequence[float] | None = None, tuned_rtol: float | None = None,
              sample_time_s: float | None = None, signals: Sequence[str] | None = None,
              progress: Callable[[int, int], None] | None = None):
    """The sweep as a tidy :class:`pandas.DataFrame` (columns :data:`COLUMNS`), rows ordered
    by road class, speed, controller, signal (the order of the arguments). ``params``: the
    seed paper's car's parameters, or a :class:`ridelab.models.ModelSetup` (a model of the
    builder: controllers ``passive`` and saved FILEs designed on it, ``signals`` its outputs
    to tabulate, default all: :mod:`ridelab.tuning._sweep_model`). ``paper_rho`` /
    ``tuned_rho``: the weights of ``l2_paper`` / ``l2_tuned`` (required for those names; the
    library holds no paper numbers: the CLI passes the paper's rho). ``tuned_rtol``: the
    gamma tolerance of the ``l2_tuned`` designs (None: the designer's default; a tuning run's
    own is :attr:`ridelab.tuning._resolve.TunedWeights.rtol`). ``sample_time_s``: also the
    RMS of every signal with the controller run at that period (``sampled_rms``; a loop that
    is unstable when sampled is a row's failure, its reason in ``status``). ``progress``:
    called with (scenarios done, scenarios) as each (road class, speed) is finished.

    Interrupted (Ctrl-C), it raises :class:`SweepInterrupted`, whose ``table`` holds the
    rows of the scenarios already finished, each as the uninterrupted sweep has it."""
    if sample_time_s is not None and not (isinstance(sample_time_s, (int, float))
                                          and not isinstance(sample_time_s, bool)
                                          and math.isfinite(sample_time_s)
                                          and sample_time_s > 0):
        raise ParameterError("run_sweep", "sample_time_s", "None or a finite period > 0 [s]",
                             sample_time_s)
    import pandas as pd
    from ..models import ModelSetup
    params = params or paper_parameters()
    if not isinstance(params, (Parameters, ModelSetup)):
        raise ParameterError("run_sweep", "params", "a ridelab Parameters or ModelSetup",
                             type(params).__name__)
    if signals is not None and not isinstance(params, ModelSetup):
        raise ParameterError("run_sweep", "signals", "None for the seed paper's car (its "
                             "signals are the Table 4 indices and the forces)", signals)
    classes = [str(c).upper() for c in road_classes]
    for c in classes:
        if c not in ISO8608_CLASSES:
            raise ParameterError("run_sweep", "road_classes", f"ISO 8608 classes "
                                 f"({', '.join(ISO8608_CLASSES)})", c)
    speeds = []
    for v in speeds_m_s:
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) \
                or v <= 0:
            raise ParameterError("run_sweep", "speeds_m_s", "finite speeds > 0 [m/s]", v)
        speeds.append(float(v))
    names = list(controllers)
    if isinstance(params, ModelSetup):
        if not classes or not speeds or not names:
            raise ParameterError("run_sweep", "scenarios", "at least one class, speed and "
                                 "controller", (classes, speeds, names))
        rows = run_model_sweep(params, classes, speeds, names, executor or SerialExecutor(),
                               None if signals is None else list(signals), sample_time_s,
                               COLUMNS, progress)
        return pd.DataFrame(rows, columns=list(COLUMNS))
    for n in names:
        if n not in CONTROLLERS and not Path(n).is_file():
            raise ParameterError("run_sweep", "controllers", f"names from {CONTROLLERS} or "
                                 "saved controller files", n)
    l2_weights = {}
    for name, field, rho, rtol in (("l2_paper", "paper_rho", paper_rho, None),
                                   ("l2_tuned", "tuned_rho", tuned_rho, tuned_rtol)):
        if name in names:
            if rho is None:
                raise ParameterError("run_sweep", field, f"the L2 weights (9 numbers) for "
                                     f"{name!r}", None)
            l2_weights[name] = (tuple(float(x) for x in rho), rtol)
    if not classes or not speeds or not names:
        raise ParameterError("run_sweep", "scenarios", "at least one class, speed and "
                             "controller", (classes, speeds, names))
    # a saved controller is one gain: checked once here, applied unchanged on every road
    specs = {n: _design(n, params, l2_weights) for n in names
             if not redesign or n not in CONTROLLERS}
    scenarios = [(c, v) for c in classes for v in speeds]
    executor = executor or SerialExecutor()
    rows = evaluate_scenarios(executor, _scenario, (params, specs, names, redesign,
                                                    l2_weights, sample_time_s),
                              scenarios, COLUMNS, progress)
    return pd.DataFrame(rows, columns=list(COLUMNS))


__all__ = ["run_sweep", "SweepInterrupted", "CONTROLLERS", "COLUMNS", "SIGNALS", "COST_SIGNALS"]
