"""Scenario sweeps on a model of the builder: road class x speed x controller, one tidy table.

:func:`ridelab.tuning.run_sweep` with a :class:`ridelab.models.ModelSetup` for ``params``
comes here. Controllers: ``passive`` and saved controller FILEs designed on the model
(``ridelab design l2|lqg|optimal --model ... --save FILE``). A file is one controller, applied
unchanged on every road: a file designed on another vehicle is refused with a
:class:`ridelab.errors.PlantMismatchError` naming each difference (the road is not compared:
the sweep sets it). A full-state gain that feeds back road-filter states then acts on every
road's states as it was designed to on its own road; it is not redesigned (the named designs
of the seed paper's sweep are the paper's car's).

The table has the columns of :data:`ridelab.tuning.COLUMNS`, one row per (road class, speed,
controller, signal). Signals: ``signals`` (default: every output of the model's plant), then
the cost figures of :func:`ridelab.analysis.ride_cost` that are not outputs, as in the
paper's sweep: per actuator the mean power ``mean_power_<actuator>_w`` (its ``rms`` column
holds the mean), per tyre the dynamic tyre force ``tyre_force_<tyre>_n`` with its 3-sigma
value, the static load as its ``limit`` and whether 3 sigma reaches it (the wheel lifts off).
With ``sample_time_s`` the ``sampled_rms`` column holds the RMS with the controller run at
that period (:func:`ridelab.analysis.evaluate_sampled`, exact over continuous time).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Callable, Sequence

from ..errors import ParameterError, PlantMismatchError
from ..models import ModelSetup, signals as S
from ._executors import Executor

#: The cost quantities that are not outputs of the plant, with the unit suffix of their row.
_COST_QUANTITIES = (("mean_power", "w"), ("tyre_force", "n"))


def _saved(path: str, setup: ModelSetup):
    """The controller of a saved FILE, refused unless it was designed on ``setup``'s vehicle
    (any road)."""
    from ..controllers import describe_differences, read_saved_controller
    saved = read_saved_controller(path)
    recorded = saved.params
    if not isinstance(recorded, ModelSetup):
        what = "no vehicle" if recorded is None else "the seed paper's car"
        raise PlantMismatchError("run_sweep", "controllers", f"a controller designed on the "
                                 f"model {setup.name} ({path} records {what})",
                                 {"model": None if recorded is None else "yang2021"},
                                 [("model", setup.name, what)])
    diff = [d for d in setup.differences(recorded) if not d[0].startswith("road.")]
    if diff:
        raise PlantMismatchError("run_sweep", "controllers", f"a controller designed on the "
                                 f"sweep's vehicle ({path} differs: "
                                 f"{describe_differences(diff)})",
                                 {k: g for k, _, g in diff}, diff)
    return saved.controller


def check_model_controllers(names: Sequence[str], setup: ModelSetup) -> dict[str, Any]:
    """The controllers of a model sweep by name (``passive``, saved FILEs), each checked once
    (module docstring)."""
    from ..controllers import Passive
    out: dict[str, Any] = {}
    for name in names:
        if name == "passive":
            out[name] = Passive()
        elif Path(name).is_file():
            out[name] = _saved(name, setup)
        else:
            raise ParameterError("run_sweep", "controllers", f"passive or saved controller "
                                 f"files for the model {setup.name} (the named designs are "
                                 "the seed paper's; design one with 'ridelab design "
                                 "l2|lqg|optimal --model ... --save FILE')", name)
    return out


def signal_rows(base: dict, names, rms: dict | None, passive: dict, held: dict | None,
                status: str) -> list[dict[str, Any]]:
    """The rows of a sweep's table for the outputs ``names`` (the columns of ``COLUMNS``):
    their RMS (NaN where the scenario failed, ``rms`` None), passive RMS and ratio, and the
    RMS held between samples (None without a controller period)."""
    rows = []
    for sig in names:
        value = float("nan") if rms is None else rms[sig]
        ref = passive[sig]
        rows.append({**base, "signal": sig, "unit": S.unit_of(sig), "rms": value,
                     "passive_rms": ref, "ratio_to_passive": (value / ref) if ref > 0 else None,
                     "three_sigma": None, "limit": None, "limit_passed": None,
                     "sampled_rms": None if held is None else held[sig], "status": status})
    return rows


def _cost_rows(cost) -> dict[str, Any]:
    """The :data:`_COST_QUANTITIES` rows of a :class:`ridelab.analysis.RideCost`, by row name."""
    return {f"{r.quantity}_{r.channel}_{unit}": r for r in cost.rows
            for quantity, unit in _COST_QUANTITIES if r.quantity == quantity}


def _model_scenario(shared, chunk) -> list[list[dict[str, Any]]]:
    """Worker: evaluate every controller in each (class, speed) of ``chunk``."""
    from ..analysis import evaluate_sampled, ride_cost, state_covariance, stationary_rms
    from ..controllers import Passive
    from ._resolve import plant_for
    setup, controllers, signals, sample_time_s = shared
    out = []
    for road_class, speed in chunk:
        s = setup.replace_road(iso_class=road_class, speed_m_s=speed)
        passive_plant = plant_for(Passive(), s)
        passive_loop = Passive().closed_loop(passive_plant)
        P0 = state_covariance(passive_loop)          # once per scenario, for every controller
        names = list(signals) if signals is not None else list(passive_plant.output_names)
        passive = stationary_rms(passive_loop, names, P0)
        rows = []
        for name, controller in controllers.items():
            status, rms, cost, held = "ok", None, {}, None
            try:
                plant = plant_for(controller, s)
                loop = controller.closed_loop(plant)
                P = state_covariance(loop)
                rms = stationary_rms(loop, names, P)
                cost = _cost_rows(ride_cost(plant, loop, passive_loop, P=P, P_passive=P0))
                if sample_time_s is not None:
                    held = rms if isinstance(controller, Passive) else dict(
                        evaluate_sampled(plant, controller, sample_time_s,
                                         outputs=names).rms_intersample)
            except Exception as err:  # noqa: BLE001 - a failed scenario is a row, not a crash
                status = f"{type(err).__name__}: {err}"[:200]
            base = {"road_class": road_class, "speed_m_s": float(speed), "controller": name}
            rows += signal_rows(base, names, rms, passive, held, status)
            for sig, r in cost.items():
                rows.append({**base, "signal": sig, "unit": r.unit, "rms": r.value,
                             "passive_rms": r.passive, "ratio_to_passive": r.ratio,
                             "three_sigma": r.three_sigma, "limit": r.limit,
                             "limit_passed": None if r.limit is None else bool(r.exceeded),
                             "sampled_rms": None, "status": status})
        out.append(rows)
    return out


class SweepInterrupted(KeyboardInterrupt):
    """Ctrl-C (or SIGTERM in the CLI) during :func:`ridelab.tuning.run_sweep`: ``.table``
    holds the rows of every scenario finished before it, in the sweep's order, each equal to
    that scenario's rows in the uninterrupted sweep (the scenarios are independent);
    ``.n_done`` of ``.n_scenarios`` were finished."""

    def __init__(self, table, n_done: int, n_scenarios: int):
        self.table, self.n_done, self.n_scenarios = table, n_done, n_scenarios
        super().__init__(f"sweep interrupted after {n_done} of {n_scenarios} scenarios")


def evaluate_scenarios(executor: Executor, fn, shared, scenarios: Sequence[Any],
                       columns: Sequence[str],
                       progress: Callable[[int, int], None] | None = None
                       ) -> list[dict[str, Any]]:
    """The rows of ``fn(shared, [scenario])`` for every scenario, in the scenarios' order,
    each scenario's rows taken as soon as it is done (:meth:`Executor.map_as_completed`);
    ``progress(done, total)`` after each. Interrupted, raises :class:`SweepInterrupted`
    with the finished scenarios' rows as a DataFrame of ``columns``."""
    done: dict[int, list[dict[str, Any]]] = {}
    try:
        for i, rows in executor.map_as_completed(fn, shared, scenarios):
            done[i] = rows
            if progress is not None:
                progress(len(done), len(scenarios))
    except KeyboardInterrupt:
        import pandas as pd
        rows = [r for i in sorted(done) for r in done[i]]
        raise SweepInterrupted(pd.DataFrame(rows, columns=list(columns)), len(done),
                               len(scenarios)) from None
    return [r for i in range(len(scenarios)) for r in done[i]]


def run_model_sweep(setup: ModelSetup, classes: Sequence[str], speeds: Sequence[float],
                    names: Sequence[str], executor: Executor, signals: Sequence[str] | None,
                    sample_time_s: float | None, columns: Sequence[str],
                    progress: Callable[[int, int], None] | None = None
                    ) -> list[dict[str, Any]]:
    """The rows of the sweep of ``setup`` (module docstring); the arguments checked by
    :func:`ridelab.tuning.run_sweep`."""
    controllers = check_model_controllers(names, setup)
    if signals is not None:
        outputs = set(setup.plant().output_names)
        for sig in signals:
            if sig not in outputs:
                raise ParameterError("run_sweep", "signals", f"outputs of the model "
                                     f"{setup.name} ({', '.join(sorted(outputs))})", sig)
    scenarios = [(c, v) for c in classes for v in speeds]
    return evaluate_scenarios(executor, _model_scenario,
                              (setup, controllers, signals, sample_time_s), scenarios, columns,
                              progress)
