"""Command-line interface: thin; parses, calls the library, prints.

JSON goes to stdout (``--json``), messages and progress to stderr. A user's mistake exits
with status 2 and one line ``ridelab: error: ...``, never a traceback.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
from typing import Sequence

from ._version import __version__
from .errors import ParameterError, RidelabError

EXIT_USER_ERROR = 2
EXIT_INTERRUPTED = 130


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, exit 2, no usage dump of every option
        raise RidelabError(f"{self.prog}: {message} (see '{self.prog} --help')")


def _say(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)


def _emit(obj, as_json: bool, text: str | None = None) -> None:
    if as_json:
        json.dump(obj, sys.stdout, indent=2, default=_json_default)
        sys.stdout.write("\n")
    else:
        print(text if text is not None else json.dumps(obj, indent=2, default=_json_default))


def _json_default(o):
    import numpy as np
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, (np.floating, np.integer)):
        return o.item()
    if isinstance(o, complex):
        return [o.real, o.imag]
    raise TypeError(f"not JSON serialisable: {type(o).__name__}")


# -- shared options -----------------------------------------------------------------------
def _add_params_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--params", metavar="FILE", help="parameter TOML file (default: the "
                   "packaged preset yang2021, the seed paper's Tables 1-3)")
    p.add_argument("--road-class", metavar="C", help="ISO 8608 road class A..H (default B)")
    p.add_argument("--speed", metavar="M_S", type=float, help="vehicle speed [m/s] (default 20)")
    p.add_argument("--rear-delay", choices=["pade", "exact"],
                   help="rear-wheel delay: second-order Padé (the paper) or exact")


def _load_params(args):
    from .params import load_parameters, paper_parameters
    params = load_parameters(args.params) if args.params else paper_parameters()
    changes = {}
    if getattr(args, "road_class", None) is not None:
        changes["iso_class"] = args.road_class
    if getattr(args, "speed", None) is not None:
        changes["speed_m_s"] = args.speed
    if getattr(args, "rear_delay", None) is not None:
        changes["rear_delay"] = args.rear_delay
    return params.replace_road(**changes) if changes else params


CONTROLLER_HELP = ("passive | l2 (the paper's rho, quadratic reading) | lqg (the driverless "
                   "baseline) | FILE (a controller saved with 'ridelab design ... --save') | "
                   "DIR (a 'ridelab tune' run: the L2 design with its best rho)")


def _tuned_weights(directory: str) -> list[float]:
    from .tuning.checkpoint import load_result
    return [float(r) for r in load_result(directory)["best"]["rho"]]


def _controller(name: str, params):
    """A controller by name, or loaded from a saved file."""
    from pathlib import Path

    from .controllers import L2GainDesign, LQGDesign, Passive, load_controller
    from .models import driver_seat_half_car
    if name == "passive":
        return Passive()
    if name == "l2":
        return L2GainDesign().design(driver_seat_half_car(params, rear_delay="pade"))
    if name == "lqg":
        return LQGDesign().design(params)
    if Path(name).is_file():
        return load_controller(name)
    if Path(name).is_dir():
        from .tuning.problem import FITNESS_RTOL
        return L2GainDesign(weights=_tuned_weights(name), rtol=FITNESS_RTOL).design(
            driver_seat_half_car(params, rear_delay="pade"))
    raise ParameterError("ridelab", "--controller", CONTROLLER_HELP, name)


def _plant_for(controller, params):
    """The 9-DOF plant the controller acts on (a state feedback needs the Padé states)."""
    from .controllers import StateFeedback
    from .models import driver_seat_half_car
    if isinstance(controller, StateFeedback):
        return driver_seat_half_car(params, rear_delay="pade")
    return driver_seat_half_car(params)


def _closed_loop(args, params):
    controller = _controller(args.controller, params)
    return controller.closed_loop(_plant_for(controller, params))


# -- commands -----------------------------------------------------------------------------
def cmd_analyze(args) -> int:
    from .analysis import stationary_rms
    from .controllers import evaluate
    from .models.signals import SIGNALS, unit_of
    params = _load_params(args)
    controller = _controller(args.controller, params)
    plant = _plant_for(controller, params)
    closed = controller.closed_loop(plant)
    rms = stationary_rms(closed, list(SIGNALS))
    ev = evaluate(plant, controller)
    power = {axle: p.mean_w for axle, p in ev.power.items()}
    out = {"controller": args.controller, "controller_name": controller.name,
           "method": "lyapunov", "rear_delay": closed.meta["rear_delay"],
           "road": dataclasses.asdict(params.road), "rms": rms,
           "units": {k: unit_of(k) for k in rms},
           "force_rms_n": {"front": rms["force_front_n"], "rear": rms["force_rear_n"]},
           "mean_power_w": power,
           "power_per_sprung_mass_w_per_kg": ev.power_per_sprung_mass_w_per_kg,
           "current_rms_a": dict(ev.current_rms_a)}
    text = "\n".join(f"{k:22s} {v:12.6g} {unit_of(k)}" for k, v in rms.items())
    text += "\n" + "\n".join(f"mean_power_{a:16s} {v:12.6g} W" for a, v in power.items())
    _emit(out, args.json, f"stationary RMS, controller {args.controller}, "
                          f"road class {params.road.iso_class} at {params.road.speed_m_s:g} m/s\n"
                          + text)
    return 0


def _parse_weights(text: str) -> list[float]:
    try:
        return [float(x) for x in text.split(",")]
    except ValueError:
        raise ParameterError("ridelab design l2", "--weights", "9 comma-separated numbers "
                             "(rho_1..rho_9 of eq 55)", text) from None


def cmd_design(args) -> int:
    import warnings

    from .controllers import (PAPER_RHO, L2GainDesign, LQGDesign, gain_in_paper_layout,
                              save_controller)
    from .controllers.storage import controller_to_dict
    from .models import driver_seat_half_car
    params = _load_params(args)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        if args.kind == "l2":
            if args.weights and args.weights_from:
                raise ParameterError("ridelab design l2", "--weights-from", "not combined "
                                     "with --weights", args.weights_from)
            weights = (_parse_weights(args.weights) if args.weights
                       else _tuned_weights(args.weights_from) if args.weights_from
                       else list(PAPER_RHO))
            designer = L2GainDesign(weights=weights, weighting=args.weighting,
                                    method=args.method, margin=args.margin)
            plant = driver_seat_half_car(params, rear_delay="pade")
            ctrl = designer.design(plant)
        else:
            ctrl = LQGDesign().design(params)
    for w in caught:
        _say(f"ridelab: warning: {w.message}")
    data = controller_to_dict(ctrl)
    info = data["info"]
    out = {"controller": ctrl.name, "type": data["type"], "info": info,
           "warnings": [str(w.message) for w in caught]}
    if args.kind == "l2":
        out["weights"] = list(designer.weights)
        out.update(gamma_min=info["gamma_min"], gamma=info["gamma"],
                   solve_time_s=info["solve_time_s"], verification=info["verification"],
                   gain={"K": data["K"], "state_names": data["state_names"],
                         "control_inputs": data["control_inputs"]})
        if args.paper_layout:
            from .models.paper_form import PAPER_STATE_NAMES
            out["gain_paper_layout"] = {"K": gain_in_paper_layout(ctrl, params).tolist(),
                                        "state_names": list(PAPER_STATE_NAMES)}
        text = (f"L2 design ({args.weighting}, {args.method}): gamma_min {info['gamma_min']:.6g}, "
                f"gamma {info['gamma']:.6g}, closed-loop H-inf norm "
                f"{info['verification'].get('hinf_norm', float('nan')):.6g}, "
                f"solve time {info['solve_time_s'] * 1e3:.1f} ms")
    else:
        out.update({k: data[k] for k in ("Ac", "Bc", "Cc", "Dc", "measurement_names",
                                          "controller_state_names")})
        text = f"LQG design on the 4-DOF half car: {len(data['controller_state_names'])} states"
    if args.save:
        save_controller(ctrl, args.save)
        _say(f"saved the controller to {args.save}")
        out["saved"] = args.save
    _emit(out, args.json, text)
    return 0


def cmd_structure(args) -> int:
    from .analysis.structure import DEFAULT_TOL, structure_report
    params = _load_params(args)
    tol = DEFAULT_TOL if args.tol is None else args.tol
    rep = structure_report(params, tol=tol)
    out = {form: r.to_dict() for form, r in rep.items()}
    out["tol"] = "automatic" if tol is None else tol
    text = "\n".join(
        f"{form:10s} states {r.n_states}  ctrb_u {r.ctrb_u}  ctrb_w {r.ctrb_w}  obsv {r.obsv}  "
        f"hidden_modes {r.hidden_modes}" for form, r in rep.items())
    _emit(out, args.json, text + "\n\n" + rep["paper_form"].explanation)
    return 0


def cmd_simulate(args) -> int:
    from .simulation import SimulationInterrupted, simulate
    params = _load_params(args)
    closed = _closed_loop(args, params)
    if args.seeds < 1:
        raise ParameterError("ridelab simulate", "--seeds", "an integer >= 1", args.seeds)
    seeds = list(range(args.seed, args.seed + args.seeds))
    signals = args.signals.split(",") if args.signals else None
    keep = "stats" if (args.stats_only and not args.out) else "series"
    if args.stats_only and args.out:
        raise ParameterError("ridelab simulate", "--stats-only", "not combined with --out "
                             "(a CSV needs the time series)", True)
    interrupted = None
    try:
        result = simulate(closed, duration_s=args.duration, dt_s=args.dt, seeds=seeds,
                          signals=signals, noise=args.noise, keep=keep,
                          initial=args.initial, burn_in_s=args.burn_in,
                          progress=None if args.quiet else _say)
    except SimulationInterrupted as exc:
        result, interrupted = exc.result, exc
        _say(f"ridelab: interrupted: {exc}; keeping the {result.n_seeds} finished seed(s)")
    if args.out and result.n_seeds:
        result.to_csv(args.out)
        _say(f"wrote {args.out}")
    rms = result.rms()
    out = {"controller": args.controller, "seeds": [int(s) for s in result.seeds],
           "requested_seeds": seeds, "interrupted": interrupted is not None,
           "duration_s": args.duration, "dt_s": args.dt, "out": args.out,
           "rms": {k: [float(x) for x in v] for k, v in rms.items()}}
    _emit(out, args.json, "\n".join(f"{k:22s} " + " ".join(f"{x:.5g}" for x in v)
                                    for k, v in rms.items()))
    return EXIT_INTERRUPTED if interrupted is not None else 0


def _parse_grid(text: str) -> list[float]:
    """'0.80:0.99:0.01' -> [0.80, 0.81, ..., 0.99] (inclusive)."""
    import numpy as np
    try:
        lo, hi, step = (float(x) for x in text.split(":"))
    except ValueError:
        raise ParameterError("ridelab estimate", "--sweep-forgetting", "START:STOP:STEP, e.g. "
                             "0.80:0.99:0.01", text) from None
    if not (0 < lo <= hi < 1 and step > 0):
        raise ParameterError("ridelab estimate", "--sweep-forgetting", "0 < START <= STOP < 1 "
                             "and STEP > 0", text)
    return [float(b) for b in np.round(np.arange(lo, hi + step / 2, step), 10)]


def cmd_estimate(args) -> int:
    from .controllers import OutputFeedback
    from .estimation import KalmanFilter, SageHusaFilter
    from .estimation.control import simulate_estimate_feedback
    from .estimation.tables import compare_filters, forgetting_search
    params = _load_params(args)
    controller = _controller(args.controller, params)
    if isinstance(controller, OutputFeedback):
        raise ParameterError("ridelab estimate", "--controller", "passive, l2 or a saved state "
                             "feedback (the LQG carries its own filter)", args.controller)
    plant = _plant_for(controller, params)
    if args.seeds < 1:
        raise ParameterError("ridelab estimate", "--seeds", "an integer >= 1", args.seeds)
    common = dict(seeds=args.seeds, duration_s=args.duration, sensor_noise=args.sensors)
    if args.sweep_forgetting:
        grid = _parse_grid(args.sweep_forgetting)
        _say(f"forgetting-factor search over {len(grid)} values, {args.seeds} seed(s) ...")
        out = forgetting_search(plant, controller, grid=grid, scenario=args.scenario, **common)
        text = "\n".join(f"b = {r['b']:.2f}  J = {r['J']['mean']:.3f} +- {r['J']['std']:.3f}"
                         for r in out["rows"]) + f"\nbest b = {out['best_b']:.2f}"
    elif args.control_from_estimate:
        modes = ("passive", "full_state", args.filter)
        out = simulate_estimate_feedback(plant, controller, modes=modes, scenario=args.scenario,
                                         forgetting=args.forgetting, **common)
        text = json.dumps(out, indent=1, default=_json_default)
    else:
        filters = {"kf": KalmanFilter()}
        if args.filter == "akf":
            filters["akf"] = SageHusaFilter(forgetting=args.forgetting)
        out = compare_filters(plant, controller, scenario=args.scenario, filters=filters,
                              **common)
        rows = [f"{sig:22s} " + "  ".join(f"{f} {v['mean']:.4g}" for f, v in d.items())
                for sig, d in out["signals"].items()]
        text = (f"mean |estimate - truth| over {args.seeds} seed(s), scenario "
                f"{args.scenario}:\n" + "\n".join(rows))
    _emit(out, args.json, text)
    return 0


def cmd_design_optimal(args) -> int:
    from .tuning import commands
    params = _load_params(args)
    _say("solving for the best linear full-state feedback (Lagrange multipliers on a weighted "
         "LQR" + (", verified by a covariance SDP" if args.verify else "") + ") ...")
    out = commands.design_optimal(minimize=args.minimize, subject_to=args.subject_to,
                                  params=params, verify=args.verify)
    _emit(out, args.json)
    return 0


def cmd_tune(args) -> int:
    from .tuning import commands
    if args.workers is not None and args.scheduler is not None:
        raise ParameterError("ridelab tune", "--workers", "not combined with --scheduler",
                             args.workers)
    if not args.resume and not args.out:
        raise ParameterError("ridelab tune", "--out", "a run directory (or --resume DIR)", None)
    params = _load_params(args) if not args.resume else None
    out = commands.tune(args.out, generations=args.generations, population=args.population,
                        seed=args.seed, workers=args.workers, scheduler=args.scheduler,
                        bounds=args.bounds, force_budget_n=args.force_budget,
                        resume_dir=args.resume, params=params, progress=not args.quiet)
    _emit(out, args.json)
    return 0


def cmd_sweep(args) -> int:
    from .tuning import commands
    params = _load_params(args)
    split = lambda text: [t for t in text.split(",") if t]
    try:
        speeds = [float(v) for v in split(args.speeds)]
    except ValueError:
        raise ParameterError("ridelab sweep", "--speeds", "comma-separated speeds [m/s]",
                             args.speeds) from None
    out = commands.sweep(split(args.road_classes), speeds, split(args.controllers),
                         tuned_dir=args.tuned, workers=args.workers, scheduler=args.scheduler,
                         params=params, csv_path=args.out)
    if args.out:
        _say(f"wrote {args.out}")
    if args.json:
        _emit(out, True)
    else:
        import pandas as pd
        print(pd.DataFrame(out["rows"]).to_string(index=False))
    return 0


def cmd_reproduce(args) -> int:
    from .paper.report import reproduce
    params = _load_params(args)
    report = reproduce(args.out, quick=args.quick, params=params,
                       progress=None if args.quiet else _say)
    counts: dict[str, int] = {}
    for e in report.entries:
        counts[e["verdict"]] = counts.get(e["verdict"], 0) + 1
    out = {"out": str(report.out_dir), "verdicts": counts, "stages": report.stages}
    _emit(out, args.json, f"report written to {report.out_dir}/report.md; verdicts: {counts}")
    return 0


def cmd_params(args) -> int:
    from .params import dumps_parameters
    params = _load_params(args)
    sys.stdout.write(dumps_parameters(params))
    return 0


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog="ridelab", description="Active-suspension research with a seated driver: "
                "the 9-DOF driver-seat-half-car of Yang et al. (2021) and beyond.")
    p.add_argument("--version", action="version", version=f"ridelab {__version__}")
    sub = p.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)

    a = sub.add_parser("analyze", help="stationary RMS of every signal (Lyapunov)")
    _add_params_options(a)
    a.add_argument("--controller", default="passive", help=CONTROLLER_HELP)
    a.add_argument("--json", action="store_true", help="JSON on stdout")
    a.set_defaults(func=cmd_analyze)

    d = sub.add_parser("design", help="design a controller: l2 (L2-gain state feedback) or "
                       "lqg (the driverless baseline)")
    dsub = d.add_subparsers(dest="kind", metavar="KIND", parser_class=_Parser, required=True)
    d2 = dsub.add_parser("l2", help="L2-gain (H-infinity) state feedback, eqs 42-56")
    _add_params_options(d2)
    d2.add_argument("--weights", metavar="R1,...,R9", help="rho_1..rho_9 of eq (55) (default: "
                    "the paper's 1,1037,255,1723,7316,40312,2345,8914,44872)")
    d2.add_argument("--weights-from", metavar="DIR", help="the best rho of a 'ridelab tune' run")
    d2.add_argument("--weighting", choices=["quadratic", "literal"], default="quadratic",
                    help="Y = diag(sqrt(rho)) y (quadratic, reproduces gamma 13.686 within 3 %%) "
                         "or diag(rho) y (literal)")
    d2.add_argument("--method", choices=["riccati", "lmi"], default="riccati",
                    help="gamma_min by the game-Riccati iteration (ms) or the LMI (54) (~1 s)")
    d2.add_argument("--margin", type=float, default=0.01,
                    help="design at gamma = (1 + margin) gamma_min (default 0.01)")
    d2.add_argument("--paper-layout", action="store_true",
                    help="also print the gain in the paper's 24-state layout")
    d2.add_argument("--save", metavar="FILE", help="store the controller (JSON)")
    d2.add_argument("--json", action="store_true")
    d2.set_defaults(func=cmd_design)
    dq = dsub.add_parser("lqg", help="LQR + Kalman filter on the half car without driver")
    _add_params_options(dq)
    dq.add_argument("--save", metavar="FILE", help="store the controller (JSON)")
    dq.add_argument("--json", action="store_true")
    dq.set_defaults(func=cmd_design)

    do = dsub.add_parser("optimal", help="the best any linear full-state feedback can do "
                         "(minimise the worst RMS ratio subject to RMS constraints)")
    _add_params_options(do)
    do.add_argument("--minimize", default="driver", help="group or signals (driver, vehicle, "
                    "eq55, table4, or names joined by +) whose worst ratio to passive is "
                    "minimised (default driver)")
    do.add_argument("--subject-to", default="vehicle<=passive", help="constraints, e.g. "
                    "vehicle<=passive,force<=265.79,390.68")
    do.add_argument("--verify", action="store_true", help="also solve the covariance SDP "
                    "(CVXPY + Clarabel, ~5 s) and compare")
    do.add_argument("--json", action="store_true")
    do.set_defaults(func=cmd_design_optimal)

    t = sub.add_parser("tune", help="genetic algorithm over the L2 weights rho (eqs 57-58)")
    _add_params_options(t)
    t.add_argument("--generations", type=int, help="generations (default 50)")
    t.add_argument("--population", type=int, default=48, help="population size (default 48)")
    t.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    t.add_argument("--workers", type=int, help="local processes (default: all cores; 1 = serial)")
    t.add_argument("--scheduler", metavar="ADDR", help="Dask scheduler tcp://HOST:PORT, or "
                   "'local' for an in-process local cluster (needs ridelab[dask])")
    t.add_argument("--bounds", default="wide", help="search bounds: paper (the printed ranges, "
                   "which exclude the paper's own rho), wide (default, log-scaled) or FILE")
    t.add_argument("--force-budget", metavar="F,R", help="RMS force budget per axle [N], e.g. "
                   "265.79,390.68")
    t.add_argument("--out", metavar="DIR", help="run directory (checkpoint after every "
                   "generation, result.json at the end)")
    t.add_argument("--resume", metavar="DIR", help="continue an interrupted run")
    t.add_argument("--quiet", action="store_true")
    t.add_argument("--json", action="store_true")
    t.set_defaults(func=cmd_tune)

    w = sub.add_parser("sweep", help="scenarios: road class x speed x controller, one table")
    _add_params_options(w)
    w.add_argument("--road-classes", default="A,B,C", help="e.g. A,B,C (default)")
    w.add_argument("--speeds", default="10,20,30", help="[m/s], e.g. 10,20,30 (default)")
    w.add_argument("--controllers", default="passive,lqg,l2_paper",
                   help="passive, lqg, l2_paper, l2_tuned (default passive,lqg,l2_paper)")
    w.add_argument("--tuned", metavar="DIR", help="a 'ridelab tune' run: adds l2_tuned")
    w.add_argument("--workers", type=int, default=1, help="local processes (default 1)")
    w.add_argument("--scheduler", metavar="ADDR", help="Dask scheduler address or 'local'")
    w.add_argument("--out", metavar="FILE.csv", help="write the tidy table")
    w.add_argument("--json", action="store_true")
    w.set_defaults(func=cmd_sweep)

    s = sub.add_parser("structure", help="controllability, observability and hidden modes")
    _add_params_options(s)
    s.add_argument("--tol", type=float, help="one fixed relative threshold for the modal tests "
                   "(default: automatic thresholds from each mode's conditioning)")
    s.add_argument("--json", action="store_true", help="JSON on stdout")
    s.set_defaults(func=cmd_structure)

    m = sub.add_parser("simulate", help="time-domain runs over seeds")
    _add_params_options(m)
    m.add_argument("--controller", default="passive", help=CONTROLLER_HELP)
    m.add_argument("--duration", type=float, default=100.0, help="[s] (default 100)")
    m.add_argument("--dt", type=float, default=0.01, help="sample time [s] (default 0.01)")
    m.add_argument("--seed", type=int, default=1, help="first seed (default 1)")
    m.add_argument("--seeds", type=int, default=1, help="number of seeds (default 1)")
    m.add_argument("--signals", help="comma-separated signal names (default: all)")
    m.add_argument("--noise", choices=["exact", "zoh"], default="exact",
                   help="noise discretisation (default exact)")
    m.add_argument("--initial", choices=["stationary", "zero"], default="stationary",
                   help="initial state: drawn from the stationary distribution (default) or 0")
    m.add_argument("--burn-in", type=float, default=None, metavar="S",
                   help="seconds simulated and discarded first (default: 20 s with the exact "
                        "delay, else 0)")
    m.add_argument("--stats-only", action="store_true",
                   help="keep only per-seed RMS and mean (bounded memory for many long runs)")
    m.add_argument("--out", metavar="FILE.csv", help="write the time series to CSV")
    m.add_argument("--quiet", action="store_true", help="no progress messages")
    m.add_argument("--json", action="store_true")
    m.set_defaults(func=cmd_simulate)

    e = sub.add_parser("estimate", help="Kalman and Sage-Husa adaptive Kalman estimation from "
                       "the six measurements of eq (74)")
    _add_params_options(e)
    e.add_argument("--controller", default="l2", help="passive | l2 (default) | FILE (a saved "
                   "state feedback)")
    e.add_argument("--filter", choices=["kf", "akf"], default="akf",
                   help="akf (default: compared with the kf) or kf alone")
    e.add_argument("--forgetting", type=float, default=0.98, help="AKF forgetting factor b "
                   "(default 0.98, the paper's choice)")
    e.add_argument("--scenario", default="nominal", help="noise scenario: nominal, "
                   "variance_step, variance_ramp, misspecified_low, misspecified_high, "
                   "dropout, stuck, spikes")
    e.add_argument("--sensors", default="paper_inferred", help="sensor-noise grade: "
                   "paper_inferred (default, inferred from Table 6) or realistic")
    e.add_argument("--seeds", type=int, default=3, help="independent runs (default 3)")
    e.add_argument("--duration", type=float, default=30.0, help="[s] per run (default 30)")
    e.add_argument("--sweep-forgetting", metavar="START:STOP:STEP",
                   help="Table 5: J of eq (95) over a grid of b, e.g. 0.80:0.99:0.01")
    e.add_argument("--control-from-estimate", action="store_true",
                   help="simulate u = K x_hat (Figure 1) beside full-state feedback and passive")
    e.add_argument("--json", action="store_true")
    e.set_defaults(func=cmd_estimate)

    r = sub.add_parser("reproduce", help="the paper's tables beside ridelab's (report folder)")
    _add_params_options(r)
    r.add_argument("--out", default="ridelab-report", help="report folder (default ridelab-report)")
    r.add_argument("--quick", action="store_true", help="skip the long stages")
    r.add_argument("--quiet", action="store_true", help="no progress messages")
    r.add_argument("--json", action="store_true")
    r.set_defaults(func=cmd_reproduce)

    q = sub.add_parser("params", help="print the parameters (preset or --params FILE) as TOML")
    _add_params_options(q)
    q.set_defaults(func=cmd_params)
    return p


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
        if not getattr(args, "command", None):
            parser.print_help(sys.stderr)
            return EXIT_USER_ERROR
        return args.func(args)
    except RidelabError as exc:
        _say(f"ridelab: error: {exc}")
        return EXIT_USER_ERROR
    except KeyboardInterrupt:
        _say("ridelab: interrupted; what was computed so far has been written")
        return EXIT_INTERRUPTED
    except BrokenPipeError:
        # the reader of stdout went away (`ridelab ... | head`): nothing left to say to it;
        # point stdout at devnull so the interpreter's final flush does not fail again
        import os
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
