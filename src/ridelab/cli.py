"""Command-line interface: thin; parses, calls the library, prints.

Every command prints a human table with units on stdout, or JSON with ``--json``;
``--out FILE`` writes the table to the file instead of printing it. Messages and progress go
to stderr (``--quiet`` silences the progress). A user's mistake exits with status 2 and one
line ``ridelab: error: ...``, never a traceback; a reader that closes stdout early
(``ridelab ... | head``) ends the command quietly with status 0 (:data:`EXIT_READER_GONE`).
"""

from __future__ import annotations

import argparse
import dataclasses
import functools
import json
import math
import sys
from typing import Sequence

from ._version import __version__
from .errors import ParameterError, RidelabError

EXIT_FAILED = 1          # a computation failed (a stage of reproduce, an infeasible design)
EXIT_USER_ERROR = 2
EXIT_INTERRUPTED = 130
#: Exit status after SIGTERM (128 + 15, as a shell reports a process that SIGTERM ended): a
#: batch scheduler's or ``kill``'s request to stop is handled as a Ctrl-C (what was computed
#: is written, a file being written is left whole or absent), then reported with this status.
EXIT_TERMINATED = 143
#: Exit status when the reader of stdout closed it early (``ridelab ... | head``): 0, quietly
#: (no BrokenPipeError traceback): what was computed is complete and the reader has the
#: part it wanted; ``set -o pipefail`` scripts see the status of ``head``.
EXIT_READER_GONE = 0


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, exit 2, no usage dump of every option
        raise RidelabError(f"{self.prog}: {message} (see '{self.prog} --help')")

    def parse_args(self, args=None, namespace=None):
        """Parse, then check every numeric flag against its declared range (see _number)."""
        ns = super().parse_args(args, namespace)
        for owner, flag, dest, rng in getattr(ns, "_ranges", ()):
            value = getattr(ns, dest, None)
            if value is not None and not rng.accepts(value):
                raise ParameterError(owner, flag, rng.expected(), value)
        return ns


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


def _cell(v) -> str:
    if isinstance(v, float):
        return f"{v:.6g}"
    return "-" if v is None else str(v)


def _table(header: Sequence[str], rows, title: str | None = None) -> str:
    """``rows`` as aligned text columns under ``header`` (numbers to 6 significant digits,
    right-aligned; text left-aligned), after a ``title`` line."""
    cells = [[_cell(v) for v in row] for row in rows]
    numeric = [all(isinstance(row[j], (int, float)) and not isinstance(row[j], bool)
                   for row in rows) if rows else False for j in range(len(header))]
    widths = [max([len(h)] + [len(r[j]) for r in cells]) for j, h in enumerate(header)]

    def line(items):
        return "  ".join(x.rjust(w) if num else x.ljust(w)
                         for x, w, num in zip(items, widths, numeric)).rstrip()

    lines = [title] if title else []
    return "\n".join(lines + [line(header)] + [line(r) for r in cells])


class _Heartbeat:
    """Progress of a command whose library call reports none: while the call runs, a line
    ``ridelab: <what>: running for N s`` on stderr every :attr:`EVERY_S` seconds (nothing
    for a call that ends sooner), and how long it took when it ran that long. ``quiet``
    (--quiet) silences it."""

    EVERY_S = 5.0

    def __init__(self, what: str, quiet: bool = False):
        self.what, self.quiet = what, quiet

    def __enter__(self):
        import threading
        import time
        self._t0, self._stop = time.perf_counter(), threading.Event()
        self._said = False
        if not self.quiet:
            self._thread = threading.Thread(target=self._beat, daemon=True)
            self._thread.start()
        return self

    def _beat(self) -> None:
        import time
        while not self._stop.wait(self.EVERY_S):
            self._said = True
            _say(f"ridelab: {self.what}: running for {time.perf_counter() - self._t0:.0f} s")

    def __exit__(self, exc_type, *_):
        import time
        self._stop.set()
        if not self.quiet:
            self._thread.join()
            if self._said and exc_type is None:
                _say(f"ridelab: {self.what}: done in {time.perf_counter() - self._t0:.1f} s")
        return False


def _add_quiet(p: argparse.ArgumentParser) -> None:
    p.add_argument("--quiet", action="store_true", help="no progress messages on stderr")


# -- declared ranges, lists and size limits ----------------------------------------------
@dataclasses.dataclass(frozen=True)
class _Range:
    """The values a numeric flag accepts: finite (an integer if ``integer``), between ``lo``
    and ``hi`` (None: unbounded), each end included unless ``lo_open`` / ``hi_open``."""

    lo: float | None = None
    hi: float | None = None
    lo_open: bool = False
    hi_open: bool = False
    integer: bool = False
    unit: str = ""

    def _text(self, x: float) -> str:
        return str(int(x)) if self.integer else f"{x:g}"

    def expected(self) -> str:
        kind = "an integer" if self.integer else "a finite number"
        lo, hi = self.lo, self.hi
        if lo is not None and hi is not None:
            text = (f"{kind} in {'(' if self.lo_open else '['}{self._text(lo)}, "
                    f"{self._text(hi)}{')' if self.hi_open else ']'}")
        elif lo is not None:
            text = f"{kind} {'>' if self.lo_open else '>='} {self._text(lo)}"
        elif hi is not None:
            text = f"{kind} {'<' if self.hi_open else '<='} {self._text(hi)}"
        else:
            text = kind
        return text + (f" [{self.unit}]" if self.unit else "")

    def accepts(self, v: float) -> bool:
        if not math.isfinite(v):
            return False
        if self.lo is not None and (v <= self.lo if self.lo_open else v < self.lo):
            return False
        return not (self.hi is not None and (v >= self.hi if self.hi_open else v > self.hi))


_MAX_SEED = 2 ** 63 - 1
_MAX_SPEED_M_S = 1000.0
#: Bounds of the genetic algorithm's sizes: its arrays grow with the population and each
#: individual is one L2 design per generation, so beyond these a run would not end.
_MAX_POPULATION = 100_000
_MAX_GENERATIONS = 1_000_000
#: The shortest estimation run: the estimation loop samples at 0.01 s and its tables average
#: over the record and its halves.
_ESTIMATION_MIN_DURATION_S = 0.1
_SECONDS = _Range(0, lo_open=True, unit="s")
_FRACTION = _Range(0, 1, lo_open=True, hi_open=True)
_COUNT = _Range(1, integer=True)
_SEED = _Range(0, _MAX_SEED, integer=True)


def _number(p: argparse.ArgumentParser, flag: str, rng: _Range, **kw) -> None:
    """``add_argument`` for a numeric flag; its range is checked after parsing (a value
    outside it exits 2 naming the flag, the range and the value); --help states it."""
    if "help" in kw:
        kw["help"] = f"{kw['help']}; {rng.expected()}"
    action = p.add_argument(flag, type=int if rng.integer else float, **kw)
    p.set_defaults(_ranges=(*(p.get_default("_ranges") or ()), (p.prog, flag, action.dest,
                                                                 rng)))


def _items(owner: str, flag: str, text: str, expected: str) -> list[str]:
    """A comma-separated list: non-empty, and no empty item (``""`` is not a default)."""
    items = [t.strip() for t in text.split(",")]
    if not all(items):
        raise ParameterError(owner, flag, expected, text)
    return items


def _floats(owner: str, flag: str, text: str, expected: str) -> list[float]:
    """A comma-separated list of finite numbers > 0."""
    try:
        values = [float(t) for t in _items(owner, flag, text, expected)]
    except ValueError:
        raise ParameterError(owner, flag, expected, text) from None
    if not all(math.isfinite(v) and v > 0 for v in values):
        raise ParameterError(owner, flag, expected, text)
    return values


def _check_output_file(owner: str, flag: str, path: str | None) -> None:
    """Before any work: an output file must not be a folder and its folder must exist."""
    from pathlib import Path
    if path is None:
        return
    target = Path(path)
    if not path.strip() or target.is_dir():
        raise ParameterError(owner, flag, "a file name (not a folder)", path)
    if not target.resolve().parent.is_dir():
        raise ParameterError(owner, flag, "a file in an existing folder", path)


#: Default limits of the size check that runs before anything is allocated: the estimated
#: memory of the arrays and printed numbers, and the seed-steps (a seed-step is one sample
#: of one seed, burn-in included; the engine runs about 4e6 of them a second on 2 cores, so
#: 1e10 is about 40 minutes). ``--max-memory GIB`` and ``--max-steps N`` raise them.
DEFAULT_MAX_MEMORY_GIB = 4.0
DEFAULT_MAX_STEPS = 1e10
_GIB = 2.0 ** 30


def _add_limit_options(p: argparse.ArgumentParser) -> None:
    _number(p, "--max-memory", _Range(0, lo_open=True, unit="GiB"), metavar="GIB",
            default=DEFAULT_MAX_MEMORY_GIB, help="refuse a run whose estimated memory exceeds "
            f"this (default {DEFAULT_MAX_MEMORY_GIB:g} GiB)")
    _number(p, "--max-steps", _Range(1), metavar="N", default=DEFAULT_MAX_STEPS,
            help="refuse a run of more seed-steps (seeds x samples, burn-in included; default "
                 f"{DEFAULT_MAX_STEPS:g}, about 40 minutes on 2 cores)")


def _add_physical_limit_options(p: argparse.ArgumentParser) -> None:
    """Limits of the loop (ridelab.simulation.Limits): any of them runs the piecewise-linear
    engine and prints its event counts. Each value is one number for every element, or
    NAME=VALUE,... by the model's names (actuators; spring-damper elements for the stops;
    front and rear on the seed paper's car)."""
    p.add_argument("--force-limit-n", metavar="F|NAME=F,...",
                   help="actuator force saturation |u| <= F [N], for every actuator or by "
                        "actuator name (e.g. fl=2000,fr=2000)")
    p.add_argument("--rate-limit-n-s", metavar="R|NAME=R,...",
                   help="actuator force rate limit |du/dt| <= R [N/s], for every actuator or "
                        "by actuator name")
    p.add_argument("--stroke-m", metavar="S|NAME=S,...",
                   help="bump stops beyond +/- S [m] of suspension travel: one number for "
                        "every suspension, or by spring-damper element name (needs "
                        "--stop-stiffness-n-per-m, or the model file's stop stiffness)")
    p.add_argument("--stop-stiffness-n-per-m", metavar="K|NAME=K,...",
                   help="stiffness of the bump stops [N/m], for every stop or by element name")
    p.add_argument("--tyre-lift-off", nargs="?", const=True, default=False, metavar="NAMES",
                   help="the tyres carry no tension (the wheel leaves the road): every tyre, "
                        "or the comma-separated contact names given")
    p.add_argument("--model-limits", action="store_true",
                   help="with --model: run with the limits the model file states "
                        "(force_limit_n, stroke_m, stop_stiffness_n_per_m), also when no other "
                        "limit is given (they fill any limit not given in every limited run)")


#: The limit flags: argparse name -> (Limits field, flag, unit).
_LIMIT_FLAGS = {"force_limit_n": ("force_limit_n", "--force-limit-n", "N"),
                "rate_limit_n_s": ("force_rate_limit_n_s", "--rate-limit-n-s", "N/s"),
                "stroke_m": ("stroke_m", "--stroke-m", "m"),
                "stop_stiffness_n_per_m": ("stop_stiffness_n_per_m", "--stop-stiffness-n-per-m",
                                           "N/m")}


def _limit_value(owner: str, flag: str, text: str, unit: str):
    """One finite number > 0, or NAME=VALUE,... (a mapping by element name)."""
    if "=" in text:
        return _named_values(owner, flag, text, f"element name=value [{unit}]")
    try:
        value = float(text)
    except ValueError:
        raise ParameterError(owner, flag, f"a finite number > 0 [{unit}] or comma-separated "
                             "NAME=VALUE pairs by element name", text) from None
    if not (math.isfinite(value) and value > 0):
        raise ParameterError(owner, flag, f"a finite number > 0 [{unit}] or comma-separated "
                             "NAME=VALUE pairs by element name", text)
    return value


def _physical_limits(args, owner: str, on_model: bool = False):
    """The Limits of the flags, or None when none is given. A Limits that the model refuses
    (a name it does not have) names the flag."""
    from .simulation import Limits
    given = {}
    for dest, (field, flag, unit) in _LIMIT_FLAGS.items():
        text = getattr(args, dest, None)
        if text is not None:
            given[field] = _limit_value(owner, flag, text, unit)
    if "stroke_m" in given and "stop_stiffness_n_per_m" not in given:
        if not on_model:
            raise ParameterError(owner, "--stop-stiffness-n-per-m", "a stiffness [N/m] for "
                                 "the bump stops of --stroke-m", None)
        given["stop_stiffness_n_per_m"] = "model"      # the model file's, if it states one
    if "stop_stiffness_n_per_m" in given and "stroke_m" not in given and not on_model:
        raise ParameterError(owner, "--stroke-m", "the stroke [m] of the bump stops of "
                             "--stop-stiffness-n-per-m", None)
    lift = args.tyre_lift_off
    if isinstance(lift, str):
        lift = _items(owner, "--tyre-lift-off", lift, "comma-separated contact names")
    if args.model_limits and not on_model:
        raise ParameterError(owner, "--model-limits", "a --model (the seed paper's car "
                             "states no limits)", True)
    if not given and lift is False and not args.model_limits:
        return None
    try:
        return Limits(**given, tyre_lift_off=lift)
    except ParameterError as exc:
        raise ParameterError(owner, _limit_flag(exc.field), exc.expected, exc.got) from None


def _limit_flag(field: str) -> str:
    """The flag of a Limits field (for a refusal)."""
    flags = {f: flag for f, flag, _ in _LIMIT_FLAGS.values()}
    flags["tyre_lift_off"] = "--tyre-lift-off"
    return flags.get(field, field)


def _event_lines(totals: dict, names=None) -> str:
    """The event counts, one line per kind, each element by name (front and rear on the
    seed paper's car)."""
    names = names or {"actuators": ["front", "rear"], "stops": ["front", "rear"],
                      "tyres": ["front", "rear"]}
    kinds = [("saturated_fraction", "saturated fraction", "{:.4f}", "actuators"),
             ("rate_limited_fraction", "rate-limited fraction", "{:.4f}", "actuators"),
             ("stop_contacts", "bump-stop contacts", "{}", "stops"),
             ("stop_contact_time_s", "bump-stop time [s]", "{:.4g}", "stops"),
             ("lift_offs", "lift-offs", "{}", "tyres"),
             ("lift_off_time_s", "lift-off time [s]", "{:.4g}", "tyres")]
    return "\n".join(f"{label:22s} " + "  ".join(f"{n} {fmt.format(totals[k + '_' + n])}"
                                                 for n in names[kind])
                     for k, label, fmt, kind in kinds)


def _check_size(args, owner: str, n_bytes: float, steps: float, what: str) -> None:
    """Refuse before allocating: the estimate beyond --max-memory or --max-steps."""
    if not n_bytes <= args.max_memory * _GIB:
        raise ParameterError(owner, "--max-memory", f"at least {n_bytes / _GIB:.3g} [GiB], the "
                             f"estimated memory of {what} (raise it, or ask for less)",
                             args.max_memory)
    if not steps <= args.max_steps:
        raise ParameterError(owner, "--max-steps", f"at least {steps:.3g}, the seed-steps of "
                             f"{what} (raise it, or ask for less)", args.max_steps)


# -- shared options -----------------------------------------------------------------------
def _add_params_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--params", metavar="FILE", help="parameter TOML file (default: the "
                   "packaged preset yang2021, the seed paper's Tables 1-3)")
    p.add_argument("--road-class", metavar="C", help="ISO 8608 road class A..H (default B)")
    # > 0 is the library's check (Road); the upper bound keeps the rear delay representable
    _number(p, "--speed", _Range(hi=_MAX_SPEED_M_S, unit="m/s"), metavar="M_S",
            help="vehicle speed [m/s] (default 20)")
    p.add_argument("--rear-delay", choices=["pade", "exact"],
                   help="rear-wheel delay: second-order Padé (the paper) or exact")


#: The road flags: argparse name -> (road field, flag).
_ROAD_FLAGS = {"road_class": ("iso_class", "--road-class"), "speed": ("speed_m_s", "--speed"),
               "rear_delay": ("rear_delay", "--rear-delay")}


def _road_flags(args) -> dict:
    """The road fields that --road-class, --speed and --rear-delay change."""
    return {field: getattr(args, dest) for dest, (field, _) in _ROAD_FLAGS.items()
            if getattr(args, dest, None) is not None}


def _load_params(args):
    from .params import load_parameters, paper_parameters
    params = load_parameters(args.params) if args.params else paper_parameters()
    changes = _road_flags(args)
    return params.replace_road(**changes) if changes else params


CONTROLLER_HELP = ("passive | l2 (the paper's rho, quadratic reading) | lqg (the driverless "
                   "baseline) | FILE (a controller saved with 'ridelab design ... --save') | "
                   "DIR (a 'ridelab tune' run: the L2 design with its best rho); a FILE or DIR "
                   "is used with the parameters it recorded (--params or road flags that "
                   "differ are refused, unless --allow-other-plant)")


MODEL_HELP = ("a packaged model (quarter_car, full_car_7dof, ...: see docs/models.md) or a "
              "model TOML file, driven by the random road of --params and the road flags "
              "(default: the paper's 9-DOF car)")


def _given_params(args):
    """(the --params file's parameters or None, the road flags' changes): with neither, a
    tuning run or a saved controller is used with the parameters it recorded; road flags
    alone change the recorded road. With ``--model``: the model's setup
    (:class:`ridelab.models.ModelSetup`) on the road of ``--params`` (else the ISO 8608
    default road, :class:`ridelab.params.Road`) in place of the parameters."""
    from .params import load_parameters
    if getattr(args, "model", None):
        return _model_setup(args), _road_flags(args)
    return (load_parameters(args.params) if getattr(args, "params", None) else None,
            _road_flags(args))


def _model_setup(args):
    """``--model NAME|FILE`` with ``--coherence`` and ``--pade-order`` on the road of
    ``--params`` (else the default ISO 8608 road); the road flags are applied by the caller."""
    from .models import ModelSetup
    from .params import Road, load_parameters
    road = load_parameters(args.params).road if getattr(args, "params", None) else Road()
    try:
        return ModelSetup.load(args.model, road, pade_order=args.pade_order,
                               coherence=args.coherence,
                               actuator_dynamics=args.actuator_dynamics)
    except ParameterError as exc:
        if exc.owner == "load_model" and exc.field == "path_or_name":   # the name or path
            raise ParameterError(f"ridelab {args.command}", "--model", exc.expected,
                                 exc.got) from None
        raise


def _add_model_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--model", metavar="NAME|FILE", help=MODEL_HELP)
    _number(p, "--coherence", _Range(-1.0, 1.0), default=1.0, metavar="GAMMA",
            help="with --model: left-right coherency of the two road tracks (1: identical, "
                 "0: independent)")
    _number(p, "--pade-order", _Range(1, 10, integer=True), default=2, metavar="N",
            help="with --model: order of the Padé approximation of each axle's delay")
    p.add_argument("--actuator-dynamics", action="store_true", help="with --model: the "
                   "actuator lags the model file publishes between the force commanded and "
                   "the force delivered (e.g. the quarter car's 1/(s/60 + 1))")


def _params_flag(given) -> str:
    """The flag a refusal of ``given`` = (parameters or None, road changes) names."""
    params, road = given
    from .models import ModelSetup
    if isinstance(params, ModelSetup):
        return "--model"
    if params is not None:
        return "--params"
    flags = dict(_ROAD_FLAGS.values())
    return "/".join(flags[k] for k in road) or "--params"


def _resolve(spec: str, given, owner: str = "ridelab", allow_other_plant: bool = False):
    """The controller ``spec`` names (:func:`ridelab.tuning.resolve_controller`) on
    ``given`` = (parameters or None, road changes), the paper's rho for ``l2``; a note on
    stderr when a file records no parameters, a warning naming the differences when it is
    used on another plant (``allow_other_plant``, --allow-other-plant)."""
    import warnings

    from .errors import OtherPlantWarning
    from .paper import PAPER_RHO
    from .tuning import resolve_controller
    params, road = given
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", OtherPlantWarning)    # said below, once
        resolved = resolve_controller(spec, params, road=road, l2_weights=PAPER_RHO,
                                      owner=owner, field="--controller",
                                      params_field=_params_flag(given),
                                      allow_other_plant=allow_other_plant)
    if resolved.notice:
        kind = "warning" if resolved.plant_differences else "note"
        _say(f"ridelab: {kind}: {resolved.notice}")
    return resolved


def _add_allow_other_plant(p: argparse.ArgumentParser) -> None:
    p.add_argument("--allow-other-plant", action="store_true", help="use a saved controller "
                   "or tuning run on other parameters than it recorded (a warning names "
                   "every difference) instead of refusing it")


def _closed_loop(args, params):
    return _resolve(args.controller, _given_params(args),
                    allow_other_plant=args.allow_other_plant).closed_loop()


# -- commands -----------------------------------------------------------------------------
def _model_plant(args):
    """``--model NAME|FILE`` closed with its random road (:func:`ridelab.models.road_driven`;
    Padé or exact delay as the road says) and that road."""
    setup, road = _given_params(args)
    setup = setup.replace_road(**road) if road else setup
    return setup.plant(), setup.road


def cmd_analyze(args) -> int:
    from .analysis import evaluate, ride_cost, state_covariance, stationary_rms
    from .controllers import Passive
    from .models import ModelSetup
    from .models.signals import SIGNALS, unit_of
    resolved = _resolve(args.controller, _given_params(args), "ridelab analyze",
                        args.allow_other_plant)
    params, controller, plant = resolved.params, resolved.controller, resolved.plant
    on_model = isinstance(params, ModelSetup)
    with _Heartbeat("analyze", args.quiet):
        closed = controller.closed_loop(plant)
        P = state_covariance(closed)                 # one Lyapunov solve for RMS and cost
        rms = stationary_rms(closed, list(closed.output_names if on_model else SIGNALS), P)
        cost = ride_cost(plant, closed, Passive().closed_loop(plant), _cost_limits(args), P=P)
        ev = None if on_model else evaluate(plant, controller)
    out = {"controller": args.controller, "controller_name": controller.name,
           "params_source": resolved.params_source, "params": params.to_dict(),
           "method": "lyapunov", "rear_delay": closed.meta["rear_delay"],
           "road": dataclasses.asdict(params.road), "rms": rms,
           "units": {k: unit_of(k) for k in rms}, "cost": cost.to_dict()}
    if on_model:
        out["model"] = params.name
        out["noise_inputs"] = list(plant.meta["noise_inputs"])
    else:
        out.update({"force_rms_n": {"front": rms["force_front_n"], "rear": rms["force_rear_n"]},
                    "mean_power_w": {axle: p.mean_w for axle, p in ev.power.items()},
                    "power_per_sprung_mass_w_per_kg": ev.power_per_sprung_mass_w_per_kg,
                    "current_rms_a": dict(ev.current_rms_a)})
    text = "\n".join(f"{k:22s} {v:12.6g} {unit_of(k)}" for k, v in rms.items())
    text += "\n\n" + cost.to_text()
    text += _sampled_figures(args, plant, controller, rms, out)
    where = f"model {params.name}, " if on_model else ""
    _emit(out, args.json, f"stationary RMS, {where}controller {args.controller}, road class "
                          f"{params.road.iso_class} at {params.road.speed_m_s:g} m/s\n" + text)
    return 0


def _design_fields(kind: str, data: dict) -> dict:
    """The JSON fields of ``design l2`` (gamma, verification, the gain with its names) or
    ``design lqg`` (the controller's matrices and names), from the controller's dict."""
    if kind == "l2":
        info = data["info"]
        return dict(gamma_min=info["gamma_min"], gamma=info["gamma"],
                    solve_time_s=info.get("solve_time_s"), verification=info["verification"],
                    gain={k: data[k] for k in ("K", "state_names", "control_inputs")})
    return {k: data[k] for k in ("Ac", "Bc", "Cc", "Dc", "measurement_names",
                                  "controller_state_names")}


def _design_cost(args, plant, controller, out) -> str:
    """The cost of a design's comfort on the plant it was designed on (its RMS force, power,
    travel and tyre load beside passive, and the 3-sigma warnings of --force-limit-n,
    --stroke-m and the model file's limits): added to ``out["cost"]``; the text table."""
    from .analysis import ride_cost
    from .controllers import Passive
    cost = ride_cost(plant, controller.closed_loop(plant), Passive().closed_loop(plant),
                     _cost_limits(args))
    out["cost"] = cost.to_dict()
    return "\n\nthe cost of its comfort (stationary, on the random road of the design):\n" \
        + cost.to_text()


def _cost_limits(args):
    """--force-limit-n and --stroke-m as :class:`ridelab.analysis.CostLimits` (over the
    limits the model file states)."""
    from .analysis import CostLimits
    return CostLimits(force_limit_n=args.force_limit_n, stroke_m=args.stroke_m)


def _add_cost_limits(p: argparse.ArgumentParser, when: str = "warn when",
                     default: str = "default: the model file's {}, if any") -> None:
    _number(p, "--force-limit-n", _Range(0, lo_open=True, unit="N"), metavar="F",
            help=f"{when} 3 sigma of an actuator force passes F "
                 f"({default.format('force_limit_n')})")
    _number(p, "--stroke-m", _Range(0, lo_open=True, unit="m"), metavar="S",
            help=f"{when} 3 sigma of a suspension travel passes S "
                 f"({default.format('stroke_m')})")


def _sampled_figures(args, plant, controller, rms, out) -> str:
    """With ``--sample-time-s``: the exact figures of the loop run at that period with the
    force held (:func:`ridelab.analysis.evaluate_sampled`), added to ``out["sampled"]``; the
    text table beside the continuous RMS."""
    if args.sample_time_s is None:
        if args.computation_delay:
            raise ParameterError("ridelab analyze", "--computation-delay",
                                 "used with --sample-time-s", "no --sample-time-s")
        return ""
    import numpy as np

    from .analysis import evaluate_sampled
    from .controllers import StateFeedback
    from .models.signals import unit_of
    T = _floats("ridelab analyze", "--sample-time-s", args.sample_time_s,
                "one finite period > 0 [s]")
    if len(T) != 1:
        raise ParameterError("ridelab analyze", "--sample-time-s", "one finite period > 0 [s]",
                             args.sample_time_s)
    if not (hasattr(controller, "K") or hasattr(controller, "Ac")):      # passive: u = 0
        controller = StateFeedback(np.zeros((2, plant.n_states)), plant.state_names,
                                   name=controller.name)
    ev = evaluate_sampled(plant, controller, T[0], args.computation_delay,
                          outputs=list(rms), continuous_rms=rms)
    out["sampled"] = ev.to_dict()
    lines = [f"\nsampled at {ev.sample_time_s:g} s (force held"
             + (", one period of computation delay" if ev.computation_delay else "")
             + f"; spectral radius {ev.spectral_radius:.6g})",
             f"{'signal':22s} {'continuous':>12s} {'at samples':>12s} {'between':>12s}"]
    lines += [f"{k:22s} {rms[k]:12.6g} {ev.rms_at_samples[k]:12.6g} "
              f"{ev.rms_intersample[k]:12.6g} {unit_of(k)}" for k in rms]
    return "\n".join(lines)


def _parse_weights(text: str) -> list[float]:
    return _floats("ridelab design l2", "--weights", text, "comma-separated finite numbers "
                   "> 0 (rho_1..rho_9 of eq 55)")


#: The plant each design is made on (recorded in a saved controller's ``made_with``).
_DESIGN_MODELS = {"l2": "driver_seat_half_car(rear_delay='pade')",
                  "lqg": "half_car (the LQG design's model without the driver)"}


def cmd_design(args) -> int:
    import warnings

    from .controllers import (
        L2GainDesign,
        LQGDesign,
        controller_to_dict,
        gain_in_paper_layout,
        save_controller,
    )
    from .models import driver_seat_half_car
    from .paper import PAPER_RHO
    from .tuning import read_tuned_weights, recorded_parameters
    owner = f"ridelab design {args.kind}"
    _check_output_file(owner, "--save", args.save)
    if getattr(args, "model", None) or _model_run(args):
        return _design_on_model(args, owner)
    if getattr(args, "weights_file", None):
        raise ParameterError(owner, "--weights-file", "given with --model (the seed paper's "
                             "car's LQG has its packaged weights)", args.weights_file)
    params = _load_params(args)
    with warnings.catch_warnings(record=True) as caught, \
            _Heartbeat(f"design {args.kind}", args.quiet):
        warnings.simplefilter("always")
        if args.kind == "l2":
            if args.weights is not None and args.weights_from is not None:
                raise ParameterError("ridelab design l2", "--weights-from", "not combined "
                                     "with --weights", args.weights_from)
            fields = {"input_penalty": args.input_penalty}
            if args.weights_from is not None:
                run = read_tuned_weights(args.weights_from)
                given = _given_params(args)
                if args.allow_other_plant:
                    params = _resolve(args.weights_from, given, owner, True).params
                else:
                    params = recorded_parameters(run.params, *given,
                                                 where=f"the tuning run {args.weights_from}",
                                                 owner=owner, field=_params_flag(given))
                fields = _run_design_fields(owner, args, run)
            weights = (_parse_weights(args.weights) if args.weights is not None
                       else list(run.weights) if args.weights_from is not None
                       else list(PAPER_RHO))
            designer = L2GainDesign(weights=weights, weighting=args.weighting,
                                    method=args.method, margin=args.margin, **fields)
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
    out.update(_design_fields(args.kind, data))
    if args.kind == "l2":
        out["weights"] = list(designer.weights)
        if args.paper_layout:
            from .models import PAPER_STATE_NAMES
            out["gain_paper_layout"] = {"K": gain_in_paper_layout(ctrl, params).tolist(),
                                        "state_names": list(PAPER_STATE_NAMES)}
        text = (f"L2 design ({args.weighting}, {args.method}): gamma_min {info['gamma_min']:.6g}, "
                f"gamma {info['gamma']:.6g}, closed-loop H-inf norm "
                f"{info['verification'].get('hinf_norm', float('nan')):.6g}, "
                f"solve time {info['solve_time_s'] * 1e3:.1f} ms")
        text += _design_cost(args, plant, ctrl, out)
    else:
        text = f"LQG design on the 4-DOF half car: {len(data['controller_state_names'])} states"
    out["params"] = params.to_dict()
    if args.save:
        save_controller(ctrl, args.save, params, _DESIGN_MODELS[args.kind])
        _say(f"saved the controller to {args.save}")
        out["saved"] = args.save
    _emit(out, args.json, text)
    return 0


def _named_values(owner: str, flag: str, text: str, what: str) -> dict[str, float]:
    """``name=value,name=value`` with each value a finite number > 0."""
    expected = f"comma-separated name=value pairs ({what}), each value a finite number > 0"
    out: dict[str, float] = {}
    for item in _items(owner, flag, text, expected):
        name, sep, value = item.partition("=")
        try:
            x = float(value)
        except ValueError:
            raise ParameterError(owner, flag, expected, text) from None
        if not sep or not name.strip() or not (math.isfinite(x) and x > 0) or name in out:
            raise ParameterError(owner, flag, expected, text)
        out[name.strip()] = x
    return out


def _model_run(args) -> bool:
    """``design l2 --weights-from DIR`` of a tuning run on a model."""
    from .models import ModelSetup
    from .tuning import read_tuned_weights
    return (args.kind == "l2" and args.weights_from is not None
            and isinstance(read_tuned_weights(args.weights_from).params, ModelSetup))


def _design_from_run(args, owner: str):
    """(designer, plant, setup) of ``design l2 --weights-from DIR`` for a run on a model: its
    best rho with its outputs, inputs and input penalty, on its model (another --model or
    road is refused naming each difference, as a saved controller is)."""
    from .controllers import L2GainDesign
    from .tuning import read_tuned_weights
    if args.weights is not None or args.paper_layout or args.outputs is not None:
        flag = ("--weights" if args.weights is not None else
                "--outputs" if args.outputs is not None else "--paper-layout")
        raise ParameterError(owner, flag, "not combined with --weights-from (the run's "
                             "weights and outputs)", True)
    run = read_tuned_weights(args.weights_from)
    fields = _run_design_fields(owner, args, run)
    resolved = _resolve(args.weights_from, _given_params(args), owner, args.allow_other_plant)
    designer = L2GainDesign(weights=list(run.weights), weighting=args.weighting,
                            method=args.method, margin=args.margin, **fields)
    return designer, resolved.plant, resolved.params


def _run_design_fields(owner: str, args, run) -> dict:
    """The L2GainDesign fields a tuning run fixes: its input penalty (a different
    --input-penalty is refused) and, where recorded, its weighted outputs and inputs."""
    if args.input_penalty not in (0.0, run.input_penalty):
        raise ParameterError(owner, "--input-penalty", f"the run's input penalty "
                             f"{run.input_penalty:g} (or left out)", args.input_penalty)
    fields = {"input_penalty": run.input_penalty}
    if run.outputs is not None:
        fields.update(performance_outputs=list(run.outputs),
                      control_inputs=list(run.control_inputs),
                      disturbance_inputs=list(run.disturbances))
    return fields


def _design_on_model(args, owner: str) -> int:
    """``design l2|lqg --model``: the design on the model's plant with the road of --params
    and the road flags; the controller records the model's setup (``--save``)."""
    import warnings

    from .controllers import L2GainDesign, LQGDesign, controller_to_dict, save_controller
    from_run = args.kind == "l2" and args.weights_from is not None
    if not from_run:
        setup, road = _given_params(args)
        setup = setup.replace_road(**road) if road else setup
    lists = {flag: _items(owner, flag, getattr(args, dest), "comma-separated names")
             for flag, dest in (("--control-inputs", "control_inputs"),
                                ("--disturbances", "disturbances"))
             if getattr(args, dest, None) is not None}
    names = {"control_inputs": lists.get("--control-inputs"),
             "disturbance_inputs": lists.get("--disturbances")}
    with warnings.catch_warnings(record=True) as caught, \
            _Heartbeat(f"design {args.kind}", args.quiet):
        warnings.simplefilter("always")
        if from_run:
            designer, plant, setup = _design_from_run(args, owner)
        elif args.kind == "l2":
            for flag, dest in (("--outputs", "outputs"), ("--weights", "weights")):
                if getattr(args, dest) is None:
                    raise ParameterError(owner, flag, "given with --model (the performance "
                                         "outputs and their weights: the paper's nine are "
                                         "the paper's car's)", None)
            if args.paper_layout:
                raise ParameterError(owner, "--paper-layout", "not combined with --model "
                                     "(the seed paper's car only)", True)
            outputs = _items(owner, "--outputs", args.outputs, "comma-separated output names")
            weights = _floats(owner, "--weights", args.weights, "comma-separated finite "
                              "numbers > 0, one per --outputs name")
            designer = L2GainDesign(weights=weights, performance_outputs=outputs,
                                    weighting=args.weighting, method=args.method,
                                    margin=args.margin, input_penalty=args.input_penalty,
                                    **names)
            plant = setup.plant(delay="pade")
        else:
            from_file = _lqg_weights_file(owner, args) if args.weights_file else {}
            for flag, dest in (("--cost", "cost"), ("--sensors", "sensors")):
                if getattr(args, dest) is None and dest not in from_file:
                    raise ParameterError(owner, flag, "given with --model (the LQR cost "
                                         "scales and the sensors with their noise), or a "
                                         f"[{dest}] table in --weights-file", None)
            designer = LQGDesign(
                cost=from_file.get("cost") or _named_values(
                    owner, "--cost", args.cost, "signal=acceptable RMS [SI]"),
                measurement_noise=from_file.get("sensors") or _named_values(
                    owner, "--sensors", args.sensors, "output=RMS noise per sample [SI]"),
                measurement_sample_time_s=from_file.get("sensor_sample_time_s",
                                                        args.sensor_sample_time_s), **names)
            plant = setup.plant()
        ctrl = designer.design(plant)
    for w in caught:
        _say(f"ridelab: warning: {w.message}")
    data = controller_to_dict(ctrl)
    out = {"controller": ctrl.name, "type": data["type"], "model": setup.name,
           "designer": designer.to_dict(), "info": data["info"],
           "warnings": [str(w.message) for w in caught], "params": setup.to_dict()}
    out.update(_design_fields(args.kind, data))
    if args.kind == "l2":
        info = data["info"]
        text = (f"L2 design on model {setup.name} ({plant.n_states} states): gamma_min "
                f"{info['gamma_min']:.6g}, gamma {info['gamma']:.6g}, closed-loop H-inf norm "
                f"{info['verification'].get('hinf_norm', float('nan')):.6g}")
        text += _design_cost(args, plant, ctrl, out)
    else:
        text = (f"LQG design on model {setup.name}: {len(data['controller_state_names'])} "
                f"controller states, sensors {', '.join(data['measurement_names'])}")
    if args.save:
        save_controller(ctrl, args.save, setup, setup.name, plant=plant)
        _say(f"saved the controller to {args.save}")
        out["saved"] = args.save
    _emit(out, args.json, text)
    return 0


def _lqg_weights_file(owner: str, args) -> dict:
    """``design lqg --model --weights-file FILE.toml``: its ``[cost]`` (signal = acceptable
    RMS [SI]) and ``[sensors]`` (output = RMS noise per sample [SI]) tables and an optional
    ``sensor_sample_time_s``; a table also given on the command line is refused (one
    source for each)."""
    import math
    import tomllib
    from pathlib import Path
    flag, path = "--weights-file", args.weights_file
    try:
        data = tomllib.loads(Path(path).read_text(encoding="utf-8"))
    except OSError as exc:
        raise ParameterError(owner, flag, "a readable TOML file", f"{path} ({exc.strerror})") \
            from None
    except tomllib.TOMLDecodeError as exc:
        raise ParameterError(owner, flag, "valid TOML", f"{path}: {exc}") from None
    unknown = sorted(set(data) - {"cost", "sensors", "sensor_sample_time_s"})
    if unknown:
        raise ParameterError(owner, flag, "the tables [cost] and [sensors] and the key "
                             "sensor_sample_time_s only", f"{path}: {', '.join(unknown)}")
    out = {}
    for table, cli_flag in (("cost", "--cost"), ("sensors", "--sensors")):
        if table not in data:
            continue
        if getattr(args, table) is not None:
            raise ParameterError(owner, cli_flag, f"not given with a [{table}] table in "
                                 f"{flag} (one or the other)", getattr(args, table))
        values = data[table]
        if not isinstance(values, dict) or not values or not all(
                isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
                and v > 0 for v in values.values()):
            raise ParameterError(owner, flag, f"a [{table}] table of names = finite numbers "
                                 "> 0 [SI]", f"{path}: {values!r}")
        out[table] = {str(k): float(v) for k, v in values.items()}
    if "sensor_sample_time_s" in data:
        out["sensor_sample_time_s"] = data["sensor_sample_time_s"]
    return out


def _model_structure(args, tol):
    """``structure --model``: controllability from the model's actuators and its road noise,
    observability from all its outputs (sensors), hidden modes."""
    from .analysis import structure
    from .models.signals import ROAD_NOISE
    plant, _ = _model_plant(args)
    name = str(plant.meta.get("model", args.model))
    rep = structure(plant, measurements=plant.output_names,
                    control_inputs=plant.meta["control_inputs"], noise_input=ROAD_NOISE,
                    tol=tol, form=name)
    text = (f"The {name} model ({rep.n_states} states, the road filter's included) has "
            f"{rep.hidden_modes} hidden mode(s): modes reached by neither its actuators nor "
            "the road noise and seen by none of its outputs.")
    return {name: dataclasses.replace(rep, explanation=text)}


def cmd_structure(args) -> int:
    from .analysis import DEFAULT_TOL, structure_report
    params = _load_params(args)
    tol = DEFAULT_TOL if args.tol is None else args.tol
    rep = _model_structure(args, tol) if getattr(args, "model", None) else \
        structure_report(params, tol=tol)
    out = {form: r.to_dict() for form, r in rep.items()}
    out["tol"] = "automatic" if tol is None else tol
    text = "\n".join(
        f"{form:10s} states {r.n_states}  ctrb_u {r.ctrb_u}  ctrb_w {r.ctrb_w}  obsv {r.obsv}  "
        f"hidden_modes {r.hidden_modes}" for form, r in rep.items())
    _emit(out, args.json, text + "\n\n" + list(rep.values())[-1].explanation)
    return 0


#: Bound on the states of a closed loop in the size estimate (the 9-DOF plant with its Padé
#: states has 22; an output feedback adds its own).
_MAX_LOOP_STATES = 64
#: Bytes of one printed number beyond its float64: the Python float, its list slot and text.
_PRINTED_NUMBER_BYTES = 72


def _simulate_plan(args, params, delay_s: float | None = None) -> tuple[int, int, float, float]:
    """(internal steps per dt M, delay steps D, samples, burn-in samples) from the arguments;
    ``delay_s``: the rear delay of the plant (default: the seed paper's car's wheelbase over
    the speed)."""
    from .simulation import EXACT_DELAY_BURN_IN_S, delay_steps
    exact = params.road.rear_delay == "exact"
    if args.burn_in is not None:
        burn = args.burn_in
    else:
        burn = EXACT_DELAY_BURN_IN_S if (exact and args.initial == "stationary") else 0.0
    n_steps, n_burn = args.duration / args.dt, burn / args.dt
    if not exact or not args.seeds * (n_steps + n_burn) <= args.max_steps:
        return 1, 0, n_steps, n_burn       # refused below whatever M and D
    try:
        M, D = delay_steps(params.half_car.wheelbase_m / params.road.speed_m_s
                           if delay_s is None else delay_s, args.dt)
    except ParameterError as exc:
        raise ParameterError("ridelab simulate", "--dt", exc.expected, args.dt) from None
    return M, D, n_steps, n_burn


def _simulate_size(args, n_sig: int, M: int, D: int, n_steps: float,
                   n_burn: float) -> tuple[float, float]:
    """Estimated bytes and seed-steps of ``simulate`` (float arithmetic: nothing is built).

    Per seed: its seed, sums, squares, means, mean squares and RMS per signal, and the printed
    numbers; per sample: the series (unless --stats-only) and the CSV's wide table (--out);
    per batch: the states and the exact rear delay's line of D states; the normal blocks."""
    from .simulation import BLOCK_ELEMENTS, DEFAULT_BATCH
    n_seeds = float(args.seeds)
    per_seed = 8 + 6 * 8 * n_sig + _PRINTED_NUMBER_BYTES * (n_sig + 1)
    samples = n_seeds * n_steps
    series = 0.0 if args.stats_only else samples * n_sig * 8
    table = samples * (n_sig + 2) * 8 if args.out else 0.0
    batch = min(n_seeds, DEFAULT_BATCH)
    work = batch * _MAX_LOOP_STATES * 8 * (D + 4) + 6 * 8 * BLOCK_ELEMENTS + 8 * n_steps
    return n_seeds * per_seed + series + table + work, n_seeds * (n_steps + n_burn) * M


def _write_simulation_csv(result, path: str) -> None:
    """``result.to_csv(path)`` (atomic); a Ctrl-C during the write leaves no partial file,
    and the one line said then tells whether ``path`` is the earlier file or absent."""
    from pathlib import Path
    existed = Path(path).is_file()
    try:
        result.to_csv(path)
        meta = result.metadata_path(path)
    except KeyboardInterrupt:
        state = ("the earlier file is left unchanged" if existed and Path(path).is_file()
                 else "no file was written")
        _say(f"ridelab: interrupted while writing {path}: {state}")
        raise _AlreadyReported() from None
    _say(f"wrote {path} (its metadata: {meta})")


class _AlreadyReported(KeyboardInterrupt):
    """An interrupt whose one line has been said already."""


def _check_limits(owner: str, limits, closed) -> None:
    """The limits resolved on the loop's model before the run: a name the model does not
    have (or a stop without a stiffness) exits 2 naming the flag."""
    from .simulation import resolve_limits
    try:
        resolve_limits(limits, closed)
    except ParameterError as exc:
        if exc.owner != "Limits":
            raise
        raise ParameterError(owner, _limit_flag(exc.field), exc.expected, exc.got) from None


def cmd_simulate(args) -> int:
    from .models.signals import SIGNALS
    from .simulation import SimulationInterrupted, simulate
    if args.road is not None:
        return _simulate_road(args)
    owner = "ridelab simulate"
    if args.seed + args.seeds - 1 > _MAX_SEED:
        raise ParameterError(owner, "--seeds", f"an integer in [1, {_MAX_SEED - args.seed + 1}]"
                             f" (the last seed --seed + --seeds - 1 below 2**63)", args.seeds)
    if args.dt > args.duration:
        raise ParameterError(owner, "--dt", f"a step no longer than --duration "
                             f"{args.duration:g} [s]", args.dt)
    if args.stats_only and args.out:
        raise ParameterError(owner, "--stats-only", "not combined with --out "
                             "(a CSV needs the time series)", True)
    _check_output_file(owner, "--out", args.out)
    # the controller's plant first: a saved one's recorded parameters size the run
    resolved = _resolve(args.controller, _given_params(args), owner, args.allow_other_plant)
    params = resolved.params
    from .models import ModelSetup
    names = resolved.plant.output_names if isinstance(params, ModelSetup) else SIGNALS
    signals = None
    if args.signals is not None:
        expected = "distinct comma-separated signal names among " + ", ".join(names)
        signals = _items(owner, "--signals", args.signals, expected)
        if len(set(signals)) != len(signals) or not set(signals) <= set(names):
            raise ParameterError(owner, "--signals", expected, args.signals)
    plan = _simulate_plan(args, params, resolved.plant.meta.get("rear_delay_s")
                          if isinstance(params, ModelSetup) else None)
    n_bytes, steps = _simulate_size(args, len(signals or names), *plan)
    on_model = isinstance(params, ModelSetup)
    limits = _physical_limits(args, owner, on_model)
    if limits is not None and not args.stats_only:   # demanded, delivered and tyre forces
        desc = params.description if on_model else {"actuator": [0, 0], "contact": [0, 0]}
        n_bytes += 8 * float(args.seeds) * plan[2] * (2 * len(desc.get("actuator", [])) +
                                                      len(desc.get("contact", [])))
    _check_size(args, owner, n_bytes, steps,
                f"{args.seeds} seed(s) x {plan[2] + plan[3]:.4g} sample(s) x "
                f"{len(signals or names)} signal(s)")
    closed = resolved.closed_loop()
    seeds = range(args.seed, args.seed + args.seeds)
    keep = "stats" if args.stats_only else "series"
    interrupted = None
    try:
        if limits is not None:
            _check_limits(owner, limits, closed)
        result = simulate(closed, duration_s=args.duration, dt_s=args.dt, seeds=seeds,
                          signals=signals, noise=args.noise, keep=keep,
                          initial=args.initial, burn_in_s=args.burn_in,
                          progress=None if args.quiet else _say, limits=limits)
    except SimulationInterrupted as exc:
        result, interrupted = exc.result, exc
        _say(f"ridelab: interrupted: {exc}; keeping the {result.n_seeds} finished seed(s)")
    if args.out and result.n_seeds:
        _write_simulation_csv(result, args.out)
    rms = result.rms()
    if not args.json and args.out:
        return EXIT_INTERRUPTED if interrupted is not None else 0    # the table is in --out
    out = {"controller": args.controller, "seeds": [int(s) for s in result.seeds],
           "requested_seeds": {"first": args.seed, "count": args.seeds},
           "interrupted": interrupted is not None,
           "duration_s": args.duration, "dt_s": args.dt, "out": args.out,
           "rms": {k: [float(x) for x in v] for k, v in rms.items()}}
    text = _simulate_table(args, result, rms)
    if limits is not None:
        out["limits"] = limits.to_dict()
        out["limits_by_element"] = result.resolved.to_dict()
        out["events"] = result.events.to_dict()
        text += "\n" + _event_lines(result.events.totals(), out["events"]["names"])
    _emit(out, args.json, text)
    return EXIT_INTERRUPTED if interrupted is not None else 0


#: Seeds shown one column each in simulate's table; beyond, their mean, std, min and max.
_SEED_COLUMNS = 6


def _simulate_table(args, result, rms) -> str:
    """simulate's human table: the RMS of each signal per seed [its unit]."""
    import numpy as np

    from .models.signals import unit_of
    title = (f"RMS over {args.duration:g} s (dt {args.dt:g} s), controller {args.controller}, "
             f"{result.n_seeds} seed(s)")
    if result.n_seeds <= _SEED_COLUMNS:
        header = ["signal", "unit", *(f"seed {int(s)}" for s in result.seeds)]
        rows = [[k, unit_of(k), *(float(x) for x in v)] for k, v in rms.items()]
    else:
        header = ["signal", "unit", "mean", "std", "min", "max"]
        rows = [[k, unit_of(k), float(np.mean(v)), float(np.std(v)), float(np.min(v)),
                 float(np.max(v))] for k, v in rms.items()]
    return _table(header, rows, title)


#: Bytes per sample of a deterministic-road run: lsim's input, state and output arrays of a
#: loop of up to _MAX_LOOP_STATES states, the signals, their metrics' weighted copies and the
#: CSV table, with a margin.
_ROAD_BYTES_PER_SAMPLE = 8 * 4 * (_MAX_LOOP_STATES + 32)


def _road_profile(args, owner: str):
    from .road import profile_from_spec
    return profile_from_spec(args.road, owner=owner, field="--road")


def _front_start(args, profile, params) -> float:
    """--front-start, else 0 for a formula profile, else the first sample + the wheelbase for
    a measured one (both wheels on the data from t = 0)."""
    from .road import MeasuredProfile
    if args.front_start is not None:
        return args.front_start
    if isinstance(profile, MeasuredProfile):
        return float(profile.distances_m[0]) + params.half_car.wheelbase_m
    return 0.0


def _road_signals(owner: str, text: str | None) -> list[str] | None:
    from .models.signals import SIGNALS
    if text is None:
        return None
    expected = "distinct comma-separated signal names among " + ", ".join(SIGNALS)
    names = _items(owner, "--signals", text, expected)
    if len(set(names)) != len(names) or not set(names) <= set(SIGNALS):
        raise ParameterError(owner, "--signals", expected, text)
    return names


def _fmt(x) -> str:
    return "-" if x is None else f"{x:.5g}"


def _simulate_road(args) -> int:
    """``simulate --road SPEC``: the response to a deterministic road, its peak, RMS and ISO
    2631-1 crest factor and VDV per signal (:func:`ridelab.simulation.deterministic_road_response`)."""
    from .outputs import atomic_write_csv
    from .simulation import deterministic_road_response, loop_road_response
    owner = "ridelab simulate"
    limit_flags = [flag for dest, (_, flag, _) in _LIMIT_FLAGS.items()
                   if getattr(args, dest, None) is not None]
    limit_flags += ["--tyre-lift-off"] if args.tyre_lift_off is not False else []
    limit_flags += ["--model-limits"] if args.model_limits else []
    if limit_flags:
        raise ParameterError(owner, limit_flags[0], "not combined with --road (the limits "
                             "engine runs on the random road)", True)
    for flag, given in (("--seeds", args.seeds != 1), ("--stats-only", args.stats_only),
                        ("--burn-in", args.burn_in is not None)):
        if given:
            raise ParameterError(owner, flag, "not combined with --road (a deterministic road "
                                 "is one run without noise)", getattr(args, flag[2:].replace(
                                     "-", "_")))
    if args.dt > args.duration:
        raise ParameterError(owner, "--dt", f"a step no longer than --duration "
                             f"{args.duration:g} [s]", args.dt)
    _check_output_file(owner, "--out", args.out)
    n = args.duration / args.dt + 1
    _check_size(args, owner, n * _ROAD_BYTES_PER_SAMPLE, n, f"{n:.4g} sample(s)")
    profile = _road_profile(args, owner)
    resolved = _resolve(args.controller, _given_params(args), owner)
    params = resolved.params
    from .models import ModelSetup
    if isinstance(params, ModelSetup):
        # a model's loop: the profile through its own road states (loop_road_response)
        if args.rear_input != "exact" or args.road_initial != "zero":
            raise ParameterError(owner, "--rear-input" if args.rear_input != "exact" else
                                 "--road-initial", "left out on a model (its axles behind "
                                 "see the profile through its Padé delay; it starts at rest "
                                 "on the profile)", True)
        names = list(resolved.plant.output_names)
        if args.signals is not None:
            expected = "distinct comma-separated output names among " + ", ".join(names)
            signals = _items(owner, "--signals", args.signals, expected)
            if len(set(signals)) != len(signals) or not set(signals) <= set(names):
                raise ParameterError(owner, "--signals", expected, args.signals)
        else:
            signals = None
        if args.road_right is not None:
            from .road import profile_from_spec
            profile = {"left": profile, "right": profile_from_spec(
                args.road_right, owner=owner, field="--road-right")}
        res = loop_road_response(resolved.closed_loop(), profile, args.duration, args.dt,
                                 front_start_m=args.front_start or 0.0)
    else:
        if args.road_right is not None:
            raise ParameterError(owner, "--road-right", "a --model of two tracks (the seed "
                                 "paper's half car has one)", args.road_right)
        signals = _road_signals(owner, args.signals)
        res = deterministic_road_response(params, profile, args.duration, args.dt,
                                          resolved.controller,
                                          front_start_m=_front_start(args, profile, params),
                                          initial=args.road_initial,
                                          rear_input=args.rear_input)
    metrics = res.metrics()
    names = signals or list(res.signals)
    if args.out:
        df = res.to_pandas()
        atomic_write_csv(args.out, df[[c for c in df.columns if c in ("road_front_m",
                                       "road_rear_m") or c in names or
                                       c.startswith("road_state:")]])
        _say(f"wrote {args.out}")
    rows = {k: dict(metrics[k]) for k in names}
    meta = metrics.to_dict()["meta"]
    out = {"controller": args.controller, "controller_name": resolved.controller.name,
           "params_source": resolved.params_source, "road": args.road, "profile": repr(profile),
           "speed_m_s": res.meta["speed_m_s"], "duration_s": args.duration, "dt_s": args.dt,
           "front_start_m": res.meta["front_start_m"], "rear_input": args.rear_input,
           "road_states": res.meta.get("road_states", list(res.road_states)),
           "initial": args.road_initial,
           "out": args.out, "metrics": rows, "meta": meta}
    head = (f"{'signal':22s} {'unit':>8s} {'peak':>11s} {'rms':>11s} {'crest':>7s} "
            f"{'w':>3s} {'a_w':>11s} {'crest_w':>7s} {'vdv':>11s}")
    lines = [f"{k:22s} {r['unit']:>8s} {_fmt(r['peak_abs']):>11s} {_fmt(r['rms']):>11s} "
             f"{_fmt(r['crest_factor']):>7s} {r['weighting'] or '-':>3s} "
             f"{_fmt(r['weighted_rms']):>11s} {_fmt(r['weighted_crest_factor']):>7s} "
             f"{_fmt(r['vdv']):>11s}" for k, r in rows.items()]
    _emit(out, args.json, f"road {args.road}, controller {args.controller}, "
                          f"{res.meta['speed_m_s']:g} m/s, {args.duration:g} s at "
                          f"{args.dt:g} s (a_w, crest_w, vdv: ISO 2631-1 weighted; vdv in "
                          "unit s^0.25)\n" + "\n".join([head, *lines]))
    return 0


#: Bounds of ``frf --points``: a log grid beyond this gives nothing a plot or a table needs.
_MAX_FRF_POINTS = 100_000


def _write_bode_png(path: str, frf) -> None:
    """One row per output: |H| (log-log) and phase [deg], through ridelab.plotting."""
    from matplotlib.figure import Figure

    from .outputs import atomic_write_with
    from .models.signals import unit_of
    from .plotting import plot_frequency_response
    n = len(frf.outputs)
    fig = Figure(figsize=(10.0, 2.8 * n), layout="constrained")
    axes = fig.subplots(n, 2, squeeze=False)
    label = frf.meta["controller"]
    for row, name in zip(axes, frf.outputs):
        plot_frequency_response(row[0], frf.f_hz, {label: frf.H[:, frf.outputs.index(name)]},
                                name, input_label=frf.input_name,
                                input_unit=unit_of(frf.input_name), phase_ax=row[1])
    atomic_write_with(path, lambda tmp: fig.savefig(tmp, format="png", dpi=100))


def cmd_frf(args) -> int:
    """Frequency response (:func:`ridelab.simulation.road_frequency_response`)."""
    import numpy as np

    from .outputs import atomic_write_csv
    from .simulation import loop_road_frequency_response, road_frequency_response
    owner = "ridelab frf"
    if not args.fmax > args.fmin:
        raise ParameterError(owner, "--fmax", f"a frequency above --fmin {args.fmin:g} [Hz]",
                             args.fmax)
    outputs = None
    if args.outputs is not None:
        outputs = _items(owner, "--outputs", args.outputs, "comma-separated output names "
                         "(signals such as head_acc_m_s2, or coordinates such as head_m)")
    for flag, path in (("--out", args.out), ("--plot", args.plot)):
        _check_output_file(owner, flag, path)
    resolved = _resolve(args.controller, _given_params(args), owner)
    f = np.logspace(math.log10(args.fmin), math.log10(args.fmax), args.points)
    from .models import ModelSetup
    try:
        if isinstance(resolved.params, ModelSetup):
            if args.input != "road_m":
                raise ParameterError(owner, "--input", "road_m on a model (the road under "
                                     "every wheel)", args.input)
            frf = loop_road_frequency_response(resolved.closed_loop(), f, outputs)
        else:
            frf = road_frequency_response(resolved.params, f, resolved.controller, args.input,
                                          outputs)
    except ParameterError as exc:
        if exc.field != "outputs":
            raise
        raise ParameterError(owner, "--outputs", exc.expected, args.outputs) from None
    if args.out:
        atomic_write_csv(args.out, frf.to_pandas())
        _say(f"wrote {args.out}")
    if args.plot:
        _write_bode_png(args.plot, frf)
        _say(f"wrote {args.plot}")
    out = {"controller": args.controller, "controller_name": resolved.controller.name,
           "params_source": resolved.params_source, "out": args.out, "plot": args.plot,
           **frf.to_dict()}
    lines = [f"{'output':22s} {'unit':>14s} {'|H| at fmin':>12s} {'peak |H|':>12s} "
             f"{'at [Hz]':>9s} {'|H| at fmax':>12s}"]
    for name in frf.outputs:
        mag = frf.magnitude(name)
        k = int(np.argmax(mag))
        lines.append(f"{name:22s} {frf.units[name]:>14s} {mag[0]:12.5g} {mag[k]:12.5g} "
                     f"{f[k]:9.4g} {mag[-1]:12.5g}")
    _emit(out, args.json, f"frequency response from {args.input}, controller "
                          f"{args.controller}, {args.fmin:g}-{args.fmax:g} Hz, {args.points} "
                          "points (table: --out, --json)\n" + "\n".join(lines))
    return 0


def _grid_bounds(text: str) -> tuple[float, float, float, int]:
    """'0.80:0.99:0.01' -> (0.80, 0.99, 0.01, 20): the bounds and the number of values,
    checked before any value is made."""
    try:
        lo, hi, step = (float(x) for x in text.split(":"))
    except ValueError:
        raise ParameterError("ridelab estimate", "--sweep-forgetting", "START:STOP:STEP, e.g. "
                             "0.80:0.99:0.01", text) from None
    if not (0 < lo <= hi < 1 and 0 < step < 1):
        raise ParameterError("ridelab estimate", "--sweep-forgetting", "0 < START <= STOP < 1 "
                             "and 0 < STEP < 1", text)
    return lo, hi, step, int(math.floor((hi - lo) / step + 0.5)) + 1


def _parse_grid(text: str) -> list[float]:
    """'0.80:0.99:0.01' -> [0.80, 0.81, ..., 0.99] (inclusive)."""
    import numpy as np
    lo, hi, step, _ = _grid_bounds(text)
    return [float(b) for b in np.round(np.arange(lo, hi + step / 2, step), 10)]


#: Sample time of the estimation runs [s] (the library's default) and their burn-in with
#: control from the estimate.
_ESTIMATION_DT_S = 0.01
_ESTIMATION_BURN_IN_S = 5.0
#: Bytes per seed-step of one estimation run, measured with tracemalloc (about 1.1 kB for the
#: truth, measurements and two filters; 0.27 kB more per forgetting factor of a sweep), with
#: a margin.
_ESTIMATION_BYTES_PER_STEP = 1500.0
_SWEEP_BYTES_PER_STEP_AND_VALUE = 400.0


def _estimate_size(args) -> tuple[float, float, str]:
    n = args.seeds * args.duration / _ESTIMATION_DT_S
    if args.sweep_forgetting is not None:
        n_grid = _grid_bounds(args.sweep_forgetting)[3]
        return (n * (_ESTIMATION_BYTES_PER_STEP + _SWEEP_BYTES_PER_STEP_AND_VALUE * n_grid),
                n * (1 + n_grid), f"{args.seeds} seed(s) x {n / args.seeds:.4g} sample(s) x "
                f"{n_grid} forgetting factor(s)")
    if args.control_from_estimate:
        n += args.seeds * _ESTIMATION_BURN_IN_S / _ESTIMATION_DT_S
        return (n * _ESTIMATION_BYTES_PER_STEP, 3 * n,
                f"{args.seeds} seed(s) x {n / args.seeds:.4g} sample(s) x 3 loops")
    return (n * _ESTIMATION_BYTES_PER_STEP, 2 * n,
            f"{args.seeds} seed(s) x {n / args.seeds:.4g} sample(s) x 2 filters")


def cmd_estimate(args) -> int:
    from .controllers import OutputFeedback
    from .estimation import (
        KalmanFilter,
        SageHusaFilter,
        compare_filters,
        forgetting_search,
        simulate_estimate_feedback,
    )
    from .paper import reference_data
    _check_size(args, "ridelab estimate", *_estimate_size(args))
    resolved = _resolve(args.controller, _given_params(args), "ridelab estimate",
                        args.allow_other_plant)
    controller = resolved.controller
    if isinstance(controller, OutputFeedback):
        raise ParameterError("ridelab estimate", "--controller", "passive, l2 or a saved state "
                             "feedback (the LQG carries its own filter)", args.controller)
    plant = resolved.plant
    from .models import ModelSetup
    sensors = args.sensors
    if "=" in sensors:                       # the user's sensors with their noise
        from .estimation import SensorGrade
        sensors = SensorGrade.of(_named_values("ridelab estimate", "--sensors", sensors,
                                               "output=RMS noise per sample at 0.01 s [SI]"))
        unknown = [n for n in sensors.measurement_names if n not in plant.output_names]
        if unknown:
            raise ParameterError("ridelab estimate", "--sensors", "outputs of the plant "
                                 f"({', '.join(plant.output_names)})", unknown)
    elif isinstance(resolved.params, ModelSetup):
        raise ParameterError("ridelab estimate", "--sensors", "the model's sensors with their "
                             "noise, NAME=SIGMA,... (the grades are the seed paper's six "
                             "sensors')", sensors)
    common = dict(seeds=args.seeds, duration_s=args.duration, sensor_noise=sensors)
    beat = _Heartbeat("estimate", args.quiet)
    if args.sweep_forgetting is not None:
        grid = _parse_grid(args.sweep_forgetting)
        if not args.quiet:
            _say(f"forgetting-factor search over {len(grid)} values, {args.seeds} seed(s) ...")
        with beat:
            out = forgetting_search(plant, controller, grid=grid, scenario=args.scenario,
                                    **common).to_dict()
        out["paper"] = reference_data()["table5"]
        text = "\n".join(f"b = {r['b']:.2f}  J = {r['J']['mean']:.3f} +- {r['J']['std']:.3f}"
                         for r in out["rows"]) + f"\nbest b = {out['best_b']:.2f}"
    elif args.control_from_estimate:
        modes = ("passive", "full_state", args.filter)
        with beat:
            out = simulate_estimate_feedback(plant, controller, modes=modes,
                                             scenario=args.scenario,
                                             forgetting=args.forgetting, **common).to_dict()
        text = _estimate_feedback_table(out, modes)
    else:
        filters = {"kf": KalmanFilter()}
        if args.filter == "akf":
            filters["akf"] = SageHusaFilter(forgetting=args.forgetting)
        with beat:
            out = compare_filters(plant, controller, scenario=args.scenario, filters=filters,
                                  **common).to_dict()
        text = _filter_table(out, list(filters), args)
    _emit(out, args.json, text)
    return 0


def _filter_table(out: dict, filters: list[str], args) -> str:
    """estimate's human table: mean |estimate - truth| per signal and filter [its unit]."""
    from .models.signals import unit_of
    rows = [[sig, unit_of(sig), *(d[f]["mean"] for f in filters)]
            for sig, d in out["signals"].items()]
    text = _table(["signal", "unit", *filters], rows, f"mean |estimate - truth| over "
                  f"{args.seeds} seed(s) of {args.duration:g} s, scenario {args.scenario}")
    ratios = {f: v for f, v in out["J_vs_kf"].items() if v is not None and f != "kf"}
    return text + "".join(f"\nJ (eq 95, {f} / kf): {v['mean']:.4g} +- {v['std']:.2g}"
                          for f, v in ratios.items())


def _estimate_feedback_table(out: dict, modes) -> str:
    """estimate --control-from-estimate's human table: the RMS of each signal per loop
    (mean over the seeds) beside the continuous-time full-state and passive RMS [unit]."""
    from .models.signals import unit_of
    m = out["modes"]
    rows = [[sig, unit_of(sig), *(m[k]["rms"][sig]["mean"] for k in modes),
             out["continuous_full_state_rms"].get(sig),
             out["continuous_passive_rms"].get(sig)] for sig in m[modes[0]]["rms"]]
    return _table(["signal", "unit", *modes, "continuous_full_state", "continuous_passive"],
                  rows, f"RMS with u = K x_hat (mean over {len(out['seeds'])} seed(s) of "
                  f"{out['duration_s']:g} s, dt {out['dt_s']:g} s, scenario {out['scenario']})")


def _optimal_table(out: dict) -> str:
    """design optimal's human summary: the bound, and per signal its RMS, the target or
    bound it is held to and their ratio [unit]."""
    from .models.signals import unit_of
    rows = []
    for kind, targets, ratios in (("minimised", "objective_targets", "objective_ratios"),
                                  ("constraint", "constraints", "constraint_ratios")):
        for sig, target in (out.get(targets) or {}).items():
            rows.append([sig, unit_of(sig), kind, (out.get("rms") or {}).get(sig), target,
                         (out.get(ratios) or {}).get(sig)])
    ratio = out.get("achieved_ratio")
    title = (f"best linear full-state feedback: status {out.get('status')}, worst ratio "
             f"{_cell(ratio)} (bound {_cell(out.get('bound_ratio'))}), constraints met: "
             f"{out.get('constraints_met')}")
    return _table(["signal", "unit", "role", "rms", "target", "ratio"], rows, title)


def cmd_design_optimal(args) -> int:
    from .controllers import OptimalDesign
    from .models import driver_seat_half_car
    for flag, text in (("--minimize", args.minimize), ("--subject-to", args.subject_to)):
        if not text.strip():
            raise ParameterError("ridelab design optimal", flag, "a non-empty expression "
                                 "(see 'ridelab design optimal --help')", text)
    owner = "ridelab design optimal"
    _check_output_file(owner, "--save", args.save)
    if getattr(args, "model", None):
        params, road = _given_params(args)
        params = params.replace_road(**road) if road else params
        plant, where = params.plant(delay="pade"), params.name
        if args.minimize == "driver" and "head_acc_m_s2" not in plant.output_names:
            raise ParameterError(owner, "--minimize", "the outputs of the model to minimise "
                                 "(names joined by +; the group 'driver' is the paper's car's)",
                                 args.minimize)
    else:
        params = _load_params(args)
        plant, where = driver_seat_half_car(params, rear_delay="pade"), "driver_seat_half_car"
    with _Heartbeat("design optimal", args.quiet):
        result = OptimalDesign(minimize=args.minimize, subject_to=args.subject_to,
                               verify=args.verify).solve(plant)
    out = result.to_dict()
    if result.status != "optimal":
        _emit(out, args.json, None if args.json else _optimal_table(out))
        _say(f"ridelab: failed: no optimal design (status {result.status}): "
             f"{result.info.get('evidence', 'see the printed result')}")
        return EXIT_FAILED
    if args.save:
        from .controllers import save_controller
        save_controller(result.controller(), args.save, params, where, plant=plant)
        _say(f"saved the controller to {args.save}")
        out["saved"] = args.save
    _emit(out, args.json, None if args.json else _optimal_table(out))
    return 0


def _parse_force_budget(text: str | None, n: int = 2) -> tuple[float, ...] | None:
    """``--force-budget "265.79,390.68"`` or ``paper`` (the paper's L2 forces,
    :data:`ridelab.paper.PAPER_FORCE_BUDGET_N`) -> (front, rear) [N]; on a model ``n`` RMS
    forces [N], one per control input."""
    from .paper import PAPER_FORCE_BUDGET_N
    if text is None:
        return None
    if text.strip() == "paper":
        return tuple(PAPER_FORCE_BUDGET_N)
    expected = (f"{n} RMS forces [N], one per control input (the paper's car: 'FRONT,REAR'), "
                "finite > 0, or 'paper'")
    values = _floats("ridelab tune", "--force-budget", text, expected)
    if len(values) != n:
        raise ParameterError("ridelab tune", "--force-budget", expected, text)
    return tuple(values)


#: TuningProblem's fields -> the tune flags that set them (a refusal names the flag).
_TUNE_FLAGS = {"outputs": "--outputs", "control_inputs": "--control-inputs",
               "disturbances": "--disturbances", "disturbance_inputs": "--disturbances",
               "force_budget_n": "--force-budget", "bounds": "--bounds",
               "input_penalty": "--input-penalty", "sample_time_s": "--sample-time-s",
               "params": "--model"}


def _tuning_problem(args, owner: str):
    """The :class:`ridelab.tuning.TuningProblem` of tune's flags: the paper's car (--params
    and the road flags) or --model with its road; --outputs, --control-inputs,
    --disturbances, --input-penalty, the limits (--force-limit-n, --stroke-m, --limits) and
    --sample-time-s. A refusal of the problem names the flag."""
    from .tuning import TuningProblem
    if getattr(args, "model", None):
        setup, road = _given_params(args)
        params = setup.replace_road(**road) if road else setup
    else:
        params = _load_params(args)
    names = {dest: None if getattr(args, dest) is None else
             _items(owner, flag, getattr(args, dest), "comma-separated names")
             for dest, flag in (("outputs", "--outputs"), ("control_inputs", "--control-inputs"),
                                ("disturbances", "--disturbances"))}
    limits = (_cost_limits(args)
              if args.limits or args.force_limit_n is not None or args.stroke_m is not None
              else None)
    from .errors import ModelStructureError
    try:
        problem = TuningProblem(params=params, bounds=args.bounds or "wide",
                                outputs=names["outputs"],
                                control_inputs=names["control_inputs"],
                                disturbances=names["disturbances"],
                                input_penalty=args.input_penalty or 0.0, limits=limits,
                                sample_time_s=args.sample_time_s)
        budget = _parse_force_budget(args.force_budget, len(problem.control_inputs))
        problem = dataclasses.replace(problem, force_budget_n=budget)
    except ParameterError as err:
        if err.field not in _TUNE_FLAGS:
            raise
        raise ParameterError(owner, _TUNE_FLAGS[err.field], err.expected, err.got) from None
    try:
        problem.fitness_data()                  # the structure of the L2 problem, once
    except ModelStructureError as err:
        if not str(err).startswith("D12"):
            raise
        raise ParameterError(owner, "--input-penalty", "a weight R > 0 of the control inputs, "
                             f"or --outputs that the forces reach directly ({err})",
                             problem.input_penalty) from None
    return problem


def _refuse_contradicting_flags(args, problem, ga: dict) -> None:
    """``tune --resume``: every flag given must equal the checkpoint's value (--generations
    may extend the run; --workers / --scheduler do not change the result)."""
    from .tuning import load_bounds, recorded_parameters
    owner = "ridelab tune --resume"

    def refuse(flag, saved, given):
        raise ParameterError(owner, flag, f"the checkpoint's value {saved!r} (or left out)",
                             given)

    for flag, key, given in (("--seed", "seed", args.seed),
                             ("--population", "population", args.population)):
        if given is not None and given != ga[key]:
            refuse(flag, ga[key], given)
    if args.bounds is not None:
        given = load_bounds(args.bounds).to_dict()
        if given != problem.bounds.to_dict():
            refuse("--bounds", problem.bounds.to_dict(), given)
    if args.force_budget is not None:
        given = _parse_force_budget(args.force_budget, len(problem.control_inputs))
        saved = problem.force_budget_n
        if saved is None or [float(x) for x in saved] != [float(x) for x in given]:
            refuse("--force-budget", None if saved is None else list(saved), list(given))
    for flag, dest, saved in (("--outputs", "outputs", problem.outputs),
                              ("--control-inputs", "control_inputs", problem.control_inputs),
                              ("--disturbances", "disturbances", problem.disturbances)):
        if getattr(args, dest) is not None:
            given = _items(owner, flag, getattr(args, dest), "comma-separated names")
            if tuple(given) != tuple(saved):
                refuse(flag, list(saved), given)
    limits = problem.limits
    for flag, given, saved in (
            ("--input-penalty", args.input_penalty, problem.input_penalty),
            ("--sample-time-s", args.sample_time_s, problem.sample_time_s),
            ("--force-limit-n", args.force_limit_n, limits and limits.force_limit_n),
            ("--stroke-m", args.stroke_m, limits and limits.stroke_m)):
        if given is not None and given != saved:
            refuse(flag, saved, given)
    if args.limits and limits is None:
        refuse("--limits", None, True)
    given = _given_params(args)
    recorded_parameters(problem.params, *given, where="the checkpointed run", owner=owner,
                        field=_params_flag(given))


def _tune_summary(result, out_dir, wall_time_s: float) -> dict:
    from .models import signals as S
    best = result.best
    rms = best.get("rms")
    problem = result.config["problem"]
    # a run on a model, or on other outputs than the paper's 9: its outputs, not Table 4
    generic = problem.get("params", {}).get("description") is not None or \
        problem.get("fitness_indices") != list(S.L2_PERFORMANCE_OUTPUTS)
    table4 = () if generic else S.TABLE4_INDICES
    controls = problem.get("control_inputs") or S.CONTROL_INPUTS
    out = {"out_dir": str(out_dir), "seed": result.seed,
           "best_rho": best["rho"], "fitness": best["fitness"], "feasible": best["feasible"],
           "eq58_holds": best.get("eq58_holds"), "eq58_violations": best.get("eq58_violations"),
           "force_budget_n": result.config["problem"]["force_budget_n"],
           "force_budget_holds": best.get("force_budget_holds"),
           "table4_rms": None if rms is None or generic else {n: rms[n] for n in table4},
           "forces_rms_n": None if rms is None else {n: rms[n] for n in controls},
           "ratio_to_passive": best.get("ratio_to_passive"),
           "gamma_min": best["gamma_min"], "n_evaluations": result.n_evaluations,
           "generations_completed": result.generations_completed,
           "failure_counts": result.failure_counts, "ga_time_s": result.timing["total_s"],
           "executor": result.executor, "wall_time_s": wall_time_s,
           "input_penalty": problem.get("input_penalty", 0.0),
           "sample_time_s": problem.get("sample_time_s"), "limits": best.get("limits")}
    if generic:
        outputs = problem["fitness_indices"]
        out.update(model=result.model, outputs=outputs,
                   outputs_rms=None if rms is None else {n: rms[n] for n in outputs})
    return out


def _tuned_cost(problem, result) -> dict | None:
    """The cost of the best design's comfort (ride_cost, with the problem's limits), beside
    its RMS: the design made again with the full checks at the tolerance the GA evaluated it
    with (the continuous loop's figures)."""
    import warnings

    from .analysis import ride_cost
    from .controllers import Passive
    if result.best.get("fitness") is None:
        return None
    plant = problem.plant()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            ctrl = problem.designer(result.best["rho"]).design(plant)
        except RidelabError:
            return None
    return ride_cost(plant, ctrl.closed_loop(plant), Passive().closed_loop(plant),
                     problem.limits).to_dict()


def _tune_text(summary: dict) -> str:
    """tune's human summary: the best rho, its fitness and feasibility, its Table 4 RMS and
    forces [unit] (the full record is result.json in the run folder)."""
    from .models.signals import unit_of
    lines = [f"run {summary['out_dir']}: {summary['generations_completed']} generation(s), "
             f"{summary['n_evaluations']} evaluation(s), {summary['wall_time_s']:.1f} s",
             "best rho: " + ", ".join(f"{r:.6g}" for r in summary["best_rho"]),
             f"fitness {_cell(summary['fitness'])}, feasible {summary['feasible']}, "
             f"eq 58 holds {summary['eq58_holds']}, gamma_min {_cell(summary['gamma_min'])}"]
    if summary.get("model"):
        lines.insert(1, f"model {summary['model']}, weighted outputs "
                        f"{', '.join(summary['outputs'])}")
    rms = {**(summary.get("table4_rms") or summary.get("outputs_rms") or {}),
           **(summary.get("forces_rms_n") or {})}
    ratio = summary.get("ratio_to_passive") or {}
    if rms:
        lines.append(_table(["signal", "unit", "rms", "ratio_to_passive"],
                            [[k, unit_of(k), v, ratio.get(k)] for k, v in rms.items()]))
    if summary.get("limits"):
        lines.append(_table(["limit", "signal", "three_sigma", "value", "holds"],
                            [[r["limit"], r["signal"], r["three_sigma"], r["value"],
                              r["holds"]] for r in summary["limits"]]))
    cost = summary.get("cost")
    if cost:
        lines.append(_table(["cost", "channel", "unit", "value", "ratio_to_passive"],
                            [[r["quantity"], r["channel"], r["unit"], r["value"], r["ratio"]]
                             for r in cost["rows"]]))
        lines += [f"warning: {w}" for w in cost["warnings"]]
    return "\n".join(lines)


def cmd_tune(args) -> int:
    """A new run writes --out (checkpoint.json each generation, result.json at the end);
    --resume continues a run with its own problem, seed and population. The folder is
    checked before any computation and locked for the whole run
    (:class:`ridelab.outputs.RunLock`); the test for an existing run is made under the lock."""
    import time

    from .outputs import RunLock, check_output_dir
    from .tuning import (
        CHECKPOINT_FILE,
        DEFAULT_GENERATIONS,
        DEFAULT_POPULATION,
        GAConfig,
        TuningProblem,
        load_checkpoint,
        make_executor,
        run_ga,
    )
    owner = "ridelab tune"
    if args.workers is not None and args.scheduler is not None:
        raise ParameterError(owner, "--workers", "not combined with --scheduler", args.workers)
    if not args.resume and not args.out:
        raise ParameterError(owner, "--out", "a run directory (or --resume DIR)", None)
    if args.resume:
        field, out = "--resume", check_output_dir(args.resume, owner, "--resume", create=False)
    else:
        field, out = "--out", check_output_dir(args.out, owner, "--out")
    with RunLock(out, owner, field):
        if args.resume:
            saved = load_checkpoint(out)
            problem = TuningProblem.from_dict(saved["config"]["problem"])
            ga = dict(saved["config"]["ga"])
            _refuse_contradicting_flags(args, problem, ga)
            ga["generations"] = (args.generations if args.generations is not None
                                 else saved["generations_requested"])
            config = GAConfig(**ga)
        else:
            if (out / CHECKPOINT_FILE).exists():
                raise ParameterError(owner, "--out", "a new directory (this one holds a run: "
                                     "continue it with --resume DIR)", str(out))
            problem = _tuning_problem(args, owner)
            config = GAConfig(
                population=DEFAULT_POPULATION if args.population is None else args.population,
                generations=DEFAULT_GENERATIONS if args.generations is None
                else args.generations, seed=0 if args.seed is None else args.seed)
        t0 = time.perf_counter()
        with make_executor(args.workers, args.scheduler) as ex:
            try:
                result = run_ga(problem, config, ex, out_dir=out, resume=bool(args.resume),
                                progress=False if args.quiet else _say)
            except KeyboardInterrupt:
                _say(f"ridelab: interrupted; finished generations are saved in {out}. "
                     f"Continue with: ridelab tune --resume {out}")
                return EXIT_INTERRUPTED
    summary = _tune_summary(result, out, time.perf_counter() - t0)
    summary["cost"] = _tuned_cost(problem, result)
    _emit(summary, args.json, None if args.json else _tune_text(summary))
    if not summary["feasible"]:
        _say("ridelab: failed: the best candidate is infeasible (eq 58, the force budget "
             f"or a limit does not hold; fitness {summary['fitness']}); result in {out}")
        return EXIT_FAILED
    return 0


#: ``ridelab sweep --controllers`` by default (on the seed paper's car).
_SWEEP_DEFAULT_CONTROLLERS = "passive,lqg,l2_paper"


def cmd_sweep(args) -> int:
    from .outputs import atomic_write_csv
    from .paper import PAPER_RHO
    from .tuning import (SweepInterrupted, make_executor, read_tuned_weights,
                         recorded_parameters, run_sweep)
    owner = "ridelab sweep"
    classes = _items(owner, "--road-classes", args.road_classes, "comma-separated ISO 8608 "
                     "road classes A..H, e.g. A,B,C")
    speeds = _floats(owner, "--speeds", args.speeds, "comma-separated finite speeds > 0 "
                     "[m/s], e.g. 10,20,30")
    controllers = _items(owner, "--controllers", args.controllers, "comma-separated "
                         "controllers among passive, lqg, l2_paper, l2_tuned or saved "
                         "controller FILEs")
    _check_output_file(owner, "--out", args.out)
    params, tuned_rho, tuned_rtol = _load_params(args), None, None
    signals = None if args.signals is None else _items(
        owner, "--signals", args.signals, "comma-separated outputs of the --model")
    if args.model:
        if args.tuned is not None:
            raise ParameterError(owner, "--tuned", "not given with --model (a tuning run "
                                 "tunes the seed paper's car)", args.tuned)
        if args.controllers == _SWEEP_DEFAULT_CONTROLLERS:
            controllers = ["passive"]
        params = _model_setup(args)
    elif signals is not None:
        raise ParameterError(owner, "--signals", "given with --model (the seed paper's car's "
                             "sweep has its Table 4 signals)", args.signals)
    if args.tuned is not None:
        # the tuned run's vehicle; the sweep sets the road itself, so the road is not compared
        run = read_tuned_weights(args.tuned)
        if not isinstance(run.params, type(params)):
            raise ParameterError(owner, "--tuned", "a tuning run of the seed paper's car (the "
                                 "sweep runs on it; on a model use analyze --model ... "
                                 "--controller DIR)", f"{args.tuned}: a run on model "
                                 f"{run.params.name}")
        from .models.signals import CONTROL_INPUTS
        from .tuning import FITNESS_INDICES
        if run.input_penalty or run.outputs not in (None, FITNESS_INDICES) or \
                run.control_inputs not in (None, CONTROL_INPUTS):
            raise ParameterError(owner, "--tuned", "a tuning run of the paper's 9 outputs and "
                                 "two forces without input penalty (the sweep's l2_tuned "
                                 "design; analyze --controller DIR designs any run)",
                                 args.tuned)
        given = _given_params(args)
        params = recorded_parameters(run.params, *given, where=f"the tuning run {args.tuned}",
                                     owner=owner, field=_params_flag(given),
                                     compare_road=False)
        tuned_rho, tuned_rtol = run.weights, run.rtol
        if "l2_tuned" not in controllers:
            controllers.append("l2_tuned")
    n_scenarios = len(classes) * len(speeds)
    df, n_done, interrupted = None, n_scenarios, False
    try:
        with make_executor(args.workers, args.scheduler) as ex, \
                _Heartbeat("sweep", args.quiet):
            df = run_sweep(classes, speeds, controllers, tuned_rho, params, ex,
                           paper_rho=PAPER_RHO if "l2_paper" in controllers and not args.model
                           else None, tuned_rtol=tuned_rtol, sample_time_s=args.sample_time_s,
                           signals=signals, progress=None if args.quiet else _ScenarioCount())
    except SweepInterrupted as exc:
        df, n_done, interrupted = exc.table, exc.n_done, True
        _say(f"ridelab: interrupted{_interrupt_cause()}: {exc}; keeping the {exc.n_done} "
             "finished scenario(s)")
    except KeyboardInterrupt:
        if df is None:
            raise
        # while the workers were being shut down: the sweep itself had finished
        interrupted = True
        _say(f"ridelab: interrupted{_interrupt_cause()} after the sweep had finished; keeping "
             f"all {n_scenarios} scenarios")
    if args.out and len(df):
        atomic_write_csv(args.out, df, index=False)
        _say(f"wrote {args.out}")
    if args.json:
        rows = [{k: (None if isinstance(v, float) and not math.isfinite(v) else v)
                 for k, v in row.items()} for row in df.to_dict(orient="records")]
        _emit({"columns": list(df.columns), "rows": rows, "csv": args.out if len(df) else None,
               "tuned_rho": None if tuned_rho is None else list(tuned_rho),
               "interrupted": interrupted,
               "scenarios": {"done": n_done, "requested": n_scenarios}}, True)
    elif not args.out:
        print(df.to_string(index=False))
    return EXIT_INTERRUPTED if interrupted else 0


class _ScenarioCount:
    """sweep's progress on stderr: ``ridelab: sweep: K of N scenarios done`` once the sweep
    has run EVERY_S seconds, then at most every EVERY_S seconds, and after the last scenario
    if it spoke before (nothing for a sweep that ends sooner, as :class:`_Heartbeat`)."""

    EVERY_S = 1.0

    def __init__(self):
        import time
        self._since, self._spoke = time.monotonic(), False

    def __call__(self, done: int, total: int) -> None:
        import time
        now = time.monotonic()
        if now - self._since >= self.EVERY_S or (done == total and self._spoke):
            self._since, self._spoke = now, True
            _say(f"ridelab: sweep: {done} of {total} scenarios done")


def _file_version(path) -> tuple[int, int] | None:
    """(inode, mtime in ns) of ``path``, None if there is no such file: an atomic rewrite
    (a new file renamed over it) changes both."""
    import os
    try:
        st = os.stat(path)
    except OSError:
        return None
    return st.st_ino, st.st_mtime_ns


def cmd_reproduce(args) -> int:
    from pathlib import Path

    from .paper import reproduce
    params = _load_params(args)
    md = Path(args.out) / "report.md"
    before = _file_version(md)
    try:
        report = reproduce(args.out, quick=args.quick, params=params,
                           progress=None if args.quiet else _say)
    except KeyboardInterrupt:
        # reproduce writes the report of the stages done, then re-raises; an interrupt
        # before the first stage (while the folder is checked) leaves none of this run's
        now = _file_version(md)
        written = now is not None and now != before
        _say(f"ridelab: interrupted{_interrupt_cause()}; " + (
            f"the report of the stages done is written in {args.out}" if written
            else "no report of this run was written"))
        raise _AlreadyReported() from None
    counts: dict[str, int] = {}
    for e in report.entries:
        counts[e["verdict"]] = counts.get(e["verdict"], 0) + 1
    failed = [f["stage"] for f in report.failures]
    out = {"out": str(report.out_dir), "verdicts": counts, "stages": report.stages,
           "failed_stages": failed}
    _emit(out, args.json, f"report written to {report.out_dir}/report.md; verdicts: {counts}")
    if failed:
        _say(f"ridelab: failed: {len(failed)} of {len(report.stages)} stages failed (their "
             f"numbers are 'not computed' in {report.out_dir}/summary.json):")
        for f in report.failures:
            _say(f"  {f['stage']}: {f['error']}")
        return EXIT_FAILED
    return 0


def cmd_params(args) -> int:
    from .params import PRESETS, dumps_parameters, preset
    name = getattr(args, "preset", None)
    if name is not None:
        from .models import packaged_model_text, packaged_models
        models = [m for m, _, _ in packaged_models()]
        if args.params:
            raise ParameterError("ridelab params", "--preset", "not combined with --params "
                                 "(one or the other)", name)
        if name in models:
            given = [flag for dest, (_, flag) in _ROAD_FLAGS.items()
                     if getattr(args, dest, None) is not None]
            if given:
                raise ParameterError("ridelab params", given[0], "not given with a model "
                                     "--preset (a model file holds no road: the commands take "
                                     "--road-class and --speed)", getattr(args, _dest(given[0])))
            sys.stdout.write(packaged_model_text(name))
            return 0
        if name not in PRESETS:
            raise ParameterError("ridelab params", "--preset", "a parameter preset ("
                                 f"{', '.join(PRESETS)}) or a packaged model ("
                                 f"{', '.join(models)}; `ridelab models` lists them)", name)
        params = preset(name)
        changes = _road_flags(args)
        if changes:
            params = params.replace_road(**changes)
    else:
        params = _load_params(args)
    sys.stdout.write(dumps_parameters(params))
    return 0


def _dest(flag: str) -> str:
    return flag.lstrip("-").replace("-", "_")


def cmd_models(args) -> int:
    from .models import packaged_models
    from .params import PRESETS
    rows = packaged_models()
    out = {"models": [{"name": n, "description": d, "source": c} for n, d, c in rows],
           "parameter_presets": list(PRESETS)}
    text = _table(["model", "description"], [(n, d) for n, d, _ in rows],
                  title="packaged models (--model NAME; `ridelab params --preset NAME` prints "
                        "one as TOML, the start of a file of your own)")
    text += ("\n\nparameter presets of the seed paper's hand-derived car (--params): "
             + ", ".join(PRESETS) + "\nsources: `ridelab models --json`, or the head of "
             "each file")
    _emit(out, args.json, text)
    return 0


def _add_road_options(m: argparse.ArgumentParser) -> None:
    """``simulate --road SPEC`` and the options of a deterministic-road run."""
    from .road import STEP_LENGTH_M
    m.add_argument("--road", metavar="SPEC", help="a deterministic road instead of the random "
                   "one: bump:height=H,length=L[,start=S], pothole:depth=D,length=L[,start=S], "
                   "sine:amplitude=A,wavelength=W[,phase=P], step:height=H[,length=L][,start=S] "
                   f"(smoothed: a half-cosine ramp, default length {STEP_LENGTH_M:g} m) [m, rad], "
                   "or FILE.csv (a measured profile); prints peak, RMS, ISO 2631-1 crest factor "
                   "and VDV per signal")
    m.add_argument("--road-right", metavar="SPEC", help="with --road on a --model of two "
                   "tracks (--coherence below 1): the right track's profile (a SPEC or "
                   "FILE.csv as --road, which then is the left track's)")
    _number(m, "--front-start", _Range(), metavar="M", default=None,
            help="with --road: front-wheel position at t = 0 [m] (default 0; for a FILE, its "
                 "first distance + the wheelbase)")
    m.add_argument("--road-initial", choices=["zero", "static"], default="zero",
                   help="with --road: start at rest at height 0 (default) or in the static "
                        "equilibrium on the road at t = 0")
    m.add_argument("--rear-input", choices=["exact", "pade"], default="exact",
                   help="with --road: the rear wheel on the profile one wheelbase behind "
                        "(default, the physical road) or on the Padé-delayed front profile")


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog="ridelab", description="Active-suspension research with a seated driver: "
                "the 9-DOF driver-seat-half-car of Yang et al. (2021) and beyond.")
    p.add_argument("--version", action="version", version=f"ridelab {__version__}")
    sub = p.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)

    a = sub.add_parser("analyze", help="stationary RMS of every signal (Lyapunov)")
    _add_params_options(a)
    a.add_argument("--controller", default="passive", help=CONTROLLER_HELP)
    _add_allow_other_plant(a)
    _add_model_options(a)
    _add_cost_limits(a)
    a.add_argument("--json", action="store_true", help="JSON on stdout")
    _add_quiet(a)
    a.add_argument("--sample-time-s", metavar="T", help="also the exact figures of the loop run "
                   "at period T [s] with the force held (at the samples and between them)")
    a.add_argument("--computation-delay", action="store_true", help="with --sample-time-s: "
                   "the force computed from the samples at t_k acts from t_k + T")
    a.set_defaults(func=cmd_analyze)

    d = sub.add_parser("design", help="design a controller: l2 (L2-gain state feedback) or "
                       "lqg (the driverless baseline)")
    dsub = d.add_subparsers(dest="kind", metavar="KIND", parser_class=_Parser, required=True)
    d2 = dsub.add_parser("l2", help="L2-gain (H-infinity) state feedback, eqs 42-56")
    _add_params_options(d2)
    d2.add_argument("--weights", metavar="R1,...,R9", help="rho_1..rho_9 of eq (55) (default: "
                    "the paper's 1,1037,255,1723,7316,40312,2345,8914,44872)")
    d2.add_argument("--weights-from", metavar="DIR", help="the best rho of a 'ridelab tune' run")
    _add_allow_other_plant(d2)
    d2.add_argument("--weighting", choices=["quadratic", "literal"], default="quadratic",
                    help="Y = diag(sqrt(rho)) y (quadratic, reproduces gamma 13.686 within 3 %%) "
                         "or diag(rho) y (literal)")
    d2.add_argument("--method", choices=["riccati", "lmi"], default="riccati",
                    help="gamma_min by the game-Riccati iteration (ms) or the LMI (54) (~1 s)")
    _number(d2, "--margin", _Range(0, 100, lo_open=True), default=0.01,
                    help="design at gamma = (1 + margin) gamma_min (default 0.01)")
    d2.add_argument("--paper-layout", action="store_true",
                    help="also print the gain in the paper's 24-state layout")
    _add_model_options(d2)
    d2.add_argument("--outputs", metavar="NAMES", help="with --model: the performance outputs "
                    "(comma-separated names of the model's outputs)")
    _number(d2, "--input-penalty", _Range(0), default=0.0, metavar="R",
            help="weight of the control inputs in the performance output (default 0)")
    d2.add_argument("--control-inputs", metavar="NAMES", help="with --model: the actuator "
                    "forces designed (default: every actuator of the model)")
    d2.add_argument("--disturbances", metavar="NAMES", help="with --model: the disturbance "
                    "inputs (default: the model's road noise inputs)")
    _add_cost_limits(d2, when="with the cost of the design's comfort: warn when")
    d2.add_argument("--save", metavar="FILE", help="store the controller (JSON)")
    d2.add_argument("--json", action="store_true")
    _add_quiet(d2)
    d2.set_defaults(func=cmd_design)
    dq = dsub.add_parser("lqg", help="LQR + Kalman filter on the half car without driver")
    _add_params_options(dq)
    _add_model_options(dq)
    dq.add_argument("--cost", metavar="NAME=RMS,...", help="with --model: the LQR cost, each "
                    "signal (an output or a control input) with its acceptable RMS [SI]")
    dq.add_argument("--sensors", metavar="NAME=SIGMA,...", help="with --model: the outputs the "
                    "Kalman filter measures, each with its RMS noise per sample [SI]")
    _number(dq, "--sensor-sample-time-s", _Range(0, lo_open=True, unit="s"), default=0.01,
            metavar="T", help="with --model: the sample time of that noise")
    dq.add_argument("--control-inputs", metavar="NAMES", help="with --model: the actuator "
                    "forces designed (default: every actuator of the model)")
    dq.add_argument("--disturbances", metavar="NAMES", help="with --model: the disturbance "
                    "inputs (default: the model's road noise inputs)")
    dq.add_argument("--weights-file", metavar="FILE.toml", help="with --model: the cost and "
                    "the sensors from a file: a [cost] table (signal = acceptable RMS [SI]), "
                    "a [sensors] table (output = RMS noise per sample [SI]) and optionally "
                    "sensor_sample_time_s, in place of --cost / --sensors")
    dq.add_argument("--save", metavar="FILE", help="store the controller (JSON)")
    dq.add_argument("--json", action="store_true")
    _add_quiet(dq)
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
    _add_model_options(do)
    do.add_argument("--save", metavar="FILE", help="store the optimal state feedback (JSON)")
    do.add_argument("--json", action="store_true")
    _add_quiet(do)
    do.set_defaults(func=cmd_design_optimal)

    t = sub.add_parser("tune", help="genetic algorithm over the L2 weights rho (eqs 57-58)")
    _add_params_options(t)
    _number(t, "--generations", _Range(0, _MAX_GENERATIONS, integer=True),
            help="generations (default 50)")
    _number(t, "--population", _Range(4, _MAX_POPULATION, integer=True),
            help="population size, even (default 48)")
    _number(t, "--seed", _SEED, help="random seed (default 0)")
    _number(t, "--workers", _COUNT, help="local processes (default: all cores; 1 = serial)")
    t.add_argument("--scheduler", metavar="ADDR", help="Dask scheduler tcp://HOST:PORT, or "
                   "'local' for an in-process local cluster (needs ridelab[dask])")
    t.add_argument("--bounds", help="search bounds: paper (the printed ranges, "
                   "which exclude the paper's own rho), wide (default, log-scaled: rho_1 = 1, "
                   "1e-3..1e8 for every other output, on a model too: a default range, not a "
                   "published one) or FILE (lower and upper, one per output)")
    t.add_argument("--force-budget", metavar="F,R", help="RMS force budget per actuator [N] "
                   "(on the paper's car per axle, e.g. 265.79,390.68), or 'paper' (the "
                   "paper's L2 forces)")
    _add_model_options(t)
    t.add_argument("--outputs", metavar="NAMES", help="the performance outputs weighted by rho "
                   "(default: the paper's 9 of eq 55; required on a model without them)")
    t.add_argument("--control-inputs", metavar="NAMES", help="the actuator forces designed "
                   "(default: every actuator of the model)")
    t.add_argument("--disturbances", metavar="NAMES", help="the disturbance inputs (default: "
                   "the model's road noise inputs)")
    _number(t, "--input-penalty", _Range(0), metavar="R", help="weight R of the control "
            "inputs in the performance output, as design l2 (default 0)")
    _add_cost_limits(t, "a candidate is infeasible when", "over the model file's {}; "
                     "implies --limits")
    t.add_argument("--limits", action="store_true", help="the 3-sigma limits as constraints: "
                   "the model file's force_limit_n and stroke_m and tyre lift-off (3 sigma of "
                   "the dynamic tyre force reaching the static load)")
    _number(t, "--sample-time-s", _Range(0, lo_open=True, unit="s"), metavar="T",
            help="the fitness of the loop run at period T with the force held (exact, "
                 "between the samples) instead of the continuous loop's")
    t.add_argument("--out", metavar="DIR", help="run directory (checkpoint after every "
                   "generation, result.json at the end)")
    t.add_argument("--resume", metavar="DIR", help="continue an interrupted run (with its "
                   "own problem, seed and population: a flag that contradicts them is refused)")
    t.add_argument("--quiet", action="store_true")
    t.add_argument("--json", action="store_true")
    t.set_defaults(func=cmd_tune)

    w = sub.add_parser("sweep", help="scenarios: road class x speed x controller, one table")
    _add_params_options(w)
    w.add_argument("--road-classes", default="A,B,C", help="e.g. A,B,C (default)")
    w.add_argument("--speeds", default="10,20,30", help="[m/s], e.g. 10,20,30 (default)")
    w.add_argument("--controllers", default=_SWEEP_DEFAULT_CONTROLLERS,
                   help="passive, lqg, l2_paper, l2_tuned or saved controller FILEs (each "
                        "one gain on every road; default passive,lqg,l2_paper); with --model: "
                        "passive (the default) and FILEs designed on the model")
    _add_model_options(w)
    w.add_argument("--signals", metavar="NAMES", help="with --model: the outputs to tabulate "
                   "(default: every output of the model)")
    w.add_argument("--tuned", metavar="DIR", help="a 'ridelab tune' run: adds l2_tuned")
    _number(w, "--sample-time-s", _Range(0, lo_open=True, unit="s"), metavar="T",
            help="also the RMS with each controller run at period T (force held; column "
                 "sampled_rms)")
    _number(w, "--workers", _COUNT, default=1, help="local processes (default 1)")
    w.add_argument("--scheduler", metavar="ADDR", help="Dask scheduler address or 'local'")
    w.add_argument("--out", metavar="FILE.csv", help="write the tidy table (then not printed)")
    w.add_argument("--json", action="store_true")
    _add_quiet(w)
    w.set_defaults(func=cmd_sweep)

    s = sub.add_parser("structure", help="controllability, observability and hidden modes")
    _add_params_options(s)
    _number(s, "--tol", _FRACTION, help="one fixed relative threshold for the modal tests "
                   "(default: automatic thresholds from each mode's conditioning)")
    _add_model_options(s)
    s.add_argument("--json", action="store_true", help="JSON on stdout")
    s.set_defaults(func=cmd_structure)

    m = sub.add_parser("simulate", help="time-domain runs over seeds")
    _add_params_options(m)
    _add_model_options(m)
    m.add_argument("--controller", default="passive", help=CONTROLLER_HELP)
    _add_allow_other_plant(m)
    _number(m, "--duration", _SECONDS, default=100.0, help="[s] (default 100)")
    _number(m, "--dt", _SECONDS, default=0.01, help="sample time [s] (default 0.01)")
    _number(m, "--seed", _SEED, default=1, help="first seed (default 1)")
    _number(m, "--seeds", _COUNT, default=1, help="number of seeds (default 1)")
    m.add_argument("--signals", help="comma-separated signal names (default: all)")
    m.add_argument("--noise", choices=["exact", "zoh"], default="exact",
                   help="noise discretisation (default exact)")
    m.add_argument("--initial", choices=["stationary", "zero"], default="stationary",
                   help="initial state: drawn from the stationary distribution (default) or 0")
    _number(m, "--burn-in", _Range(0, unit="s"), default=None, metavar="S",
                   help="seconds simulated and discarded first (default: 20 s with the exact "
                        "delay, else 0)")
    m.add_argument("--stats-only", action="store_true",
                   help="keep only per-seed RMS and mean (bounded memory for many long runs)")
    m.add_argument("--out", metavar="FILE.csv", help="write the time series to CSV (a plain "
                   "table; its metadata in FILE.csv.json); the table is then not printed")
    m.add_argument("--quiet", action="store_true", help="no progress messages")
    m.add_argument("--json", action="store_true")
    _add_limit_options(m)
    _add_road_options(m)
    _add_physical_limit_options(m)
    m.set_defaults(func=cmd_simulate)

    e = sub.add_parser("estimate", help="Kalman and Sage-Husa adaptive Kalman estimation from "
                       "the six measurements of eq (74)")
    _add_params_options(e)
    e.add_argument("--controller", default="l2", help="passive | l2 (default) | FILE (a saved "
                   "state feedback)")
    _add_allow_other_plant(e)
    e.add_argument("--filter", choices=["kf", "akf"], default="akf",
                   help="akf (default: compared with the kf) or kf alone")
    _number(e, "--forgetting", _FRACTION, default=0.98, help="AKF forgetting factor b "
                   "(default 0.98, the paper's choice)")
    e.add_argument("--scenario", default="nominal", help="noise scenario: nominal, "
                   "variance_step, variance_ramp, misspecified_low, misspecified_high, "
                   "dropout, stuck, spikes")
    _add_model_options(e)
    e.add_argument("--sensors", default="paper_inferred", help="NAME=SIGMA,... (any outputs "
                   "with their RMS noise per sample at 0.01 s [SI]; required with --model), or "
                   "a sensor-noise grade of the paper's six sensors: "
                   "paper_inferred (default, inferred from Table 6) or realistic")
    _number(e, "--seeds", _COUNT, default=3, help="independent runs (default 3)")
    _number(e, "--duration", _Range(_ESTIMATION_MIN_DURATION_S, unit="s"), default=30.0,
            help="[s] per run (default 30)")
    e.add_argument("--sweep-forgetting", metavar="START:STOP:STEP",
                   help="Table 5: J of eq (95) over a grid of b, e.g. 0.80:0.99:0.01")
    e.add_argument("--control-from-estimate", action="store_true",
                   help="simulate u = K x_hat (Figure 1) beside full-state feedback and passive")
    e.add_argument("--json", action="store_true")
    _add_quiet(e)
    _add_limit_options(e)
    e.set_defaults(func=cmd_estimate)

    r = sub.add_parser("reproduce", help="the paper's tables beside ridelab's (report folder)")
    _add_params_options(r)
    r.add_argument("--out", default="ridelab-report", help="report folder (default ridelab-report)")
    r.add_argument("--quick", action="store_true", help="skip the long stages")
    r.add_argument("--quiet", action="store_true", help="no progress messages")
    r.add_argument("--json", action="store_true")
    r.set_defaults(func=cmd_reproduce)

    fr = sub.add_parser("frf", help="frequency response (magnitude and phase) from the road "
                        "at a wheel or an actuator force to any output")
    _add_params_options(fr)
    fr.add_argument("--controller", default="passive", help=CONTROLLER_HELP)
    _add_model_options(fr)
    fr.add_argument("--input", default="road_m", choices=["road_m", "road_front_m",
                                                          "road_rear_m", "force_front_n",
                                                          "force_rear_n"],
                    help="road_m: the road under both wheels, the rear exactly delayed (per m "
                         "of elevation, default); road_front_m / road_rear_m: one wheel [per "
                         "m]; force_front_n / force_rear_n: a force added to the actuator's "
                         "command [per N]")
    fr.add_argument("--outputs", help="comma-separated outputs (default: every signal); also "
                    "coordinates and rates, e.g. head_m, body_heave_m, body_pitch_rad")
    _number(fr, "--fmin", _Range(0, lo_open=True, unit="Hz"), default=0.1,
            help="lowest frequency (default 0.1)")
    _number(fr, "--fmax", _Range(0, 1e6, lo_open=True, unit="Hz"), default=50.0,
            help="highest frequency (default 50)")
    _number(fr, "--points", _Range(2, _MAX_FRF_POINTS, integer=True), default=200,
            help="log-spaced frequencies (default 200)")
    fr.add_argument("--out", metavar="FILE.csv", help="write the table (magnitude and phase "
                    "[deg] per output)")
    fr.add_argument("--plot", metavar="FILE.png", help="write a Bode plot (log-log magnitude, "
                    "phase)")
    fr.add_argument("--json", action="store_true")
    fr.set_defaults(func=cmd_frf)

    q = sub.add_parser("params", help="print the parameters (preset or --params FILE) as TOML")
    _add_params_options(q)
    q.add_argument("--preset", metavar="NAME", help="print this packaged model's file (see "
                   "`ridelab models`) or parameter preset instead (default: --params, or the "
                   "preset yang2021)")
    q.set_defaults(func=cmd_params)

    ml = sub.add_parser("models", help="list the packaged models, a line each")
    ml.add_argument("--json", action="store_true", help="with each model's source")
    ml.set_defaults(func=cmd_models)
    return p


@functools.lru_cache(maxsize=1)
def _parser() -> argparse.ArgumentParser:
    """The parser, built once per process: building it takes ~5 ms, which a program or test
    calling :func:`main` many times in one process pays once (its state is all static: no
    default is read from the environment or the file system when it is built, and parsing
    does not change it)."""
    return build_parser()


class _Terminated(KeyboardInterrupt):
    """Raised by SIGTERM's handler in the main thread: every path that keeps what was
    computed on a Ctrl-C (a KeyboardInterrupt) keeps it on a SIGTERM too."""


def _on_sigterm(signum, frame):
    _TERMINATED[0] = True
    if _COMMAND_RUNNING[0]:        # else the command is done: its exit status says SIGTERM
        raise _Terminated()


#: Whether a SIGTERM arrived during the current ``main`` (its exit status is then
#: EXIT_TERMINATED where it would have been EXIT_INTERRUPTED, or where the command had
#: finished when it came); whether the command is inside ``_main``'s error handling, where
#: the interrupt it raises is reported.
_TERMINATED = [False]
_COMMAND_RUNNING = [False]


def _interrupt_cause() -> str:
    """The words ' by SIGTERM' when the interrupt came from SIGTERM, else none (a Ctrl-C)."""
    return " by SIGTERM" if _TERMINATED[0] else ""


def _sigterm_as_interrupt():
    """SIGTERM handled as a Ctrl-C while ``main`` runs (the previous handler is restored
    after): only in the main thread and only where SIGTERM has its default action, so a
    caller that ignores it or handles it itself keeps its own way."""
    import contextlib
    import signal
    import threading
    if threading.current_thread() is not threading.main_thread() or \
            signal.getsignal(signal.SIGTERM) is not signal.SIG_DFL:
        return contextlib.nullcontext()

    @contextlib.contextmanager
    def handled():
        signal.signal(signal.SIGTERM, _on_sigterm)
        try:
            yield
        finally:
            signal.signal(signal.SIGTERM, signal.SIG_DFL)
    return handled()


def main(argv: Sequence[str] | None = None) -> int:
    """``ridelab ARGV``: its exit status (0 done, 1 a computation failed, 2 a user's mistake,
    130 interrupted by Ctrl-C, 143 by SIGTERM)."""
    _TERMINATED[0] = False
    with _sigterm_as_interrupt():
        code = _main(argv)
    return EXIT_TERMINATED if _TERMINATED[0] and code in (0, EXIT_INTERRUPTED) else code


def _main(argv: Sequence[str] | None) -> int:
    from .errors import NumericallyMarginalError, SolverError
    parser = _parser()
    try:
        _COMMAND_RUNNING[0] = True      # a SIGTERM from here on is the interrupt below
        try:
            args = parser.parse_args(argv)
            if not getattr(args, "command", None):
                parser.print_help(sys.stderr)
                return EXIT_USER_ERROR
            code = args.func(args)
            sys.stdout.flush()  # inside the try: a reader gone away is a BrokenPipeError here
            return code
        finally:
            _COMMAND_RUNNING[0] = False  # before the reports below: a SIGTERM is then noted
    except (SolverError, NumericallyMarginalError) as exc:   # the computation failed
        _say(f"ridelab: failed: {exc}")
        return EXIT_FAILED
    except RidelabError as exc:
        _say(f"ridelab: error: {exc}")
        return EXIT_USER_ERROR
    except KeyboardInterrupt as exc:
        if not isinstance(exc, _AlreadyReported):
            # the commands that keep partial results (simulate, sweep, tune, reproduce) say what
            # they kept themselves; the others write their outputs only when they finish
            _say(f"ridelab: interrupted{_interrupt_cause()} before the command finished; "
                 f"no output file is left half-written")
        return EXIT_INTERRUPTED
    except BrokenPipeError:
        # the reader of stdout went away (`ridelab ... | head`): nothing left to say to it,
        # and it has what it read, so the exit is quiet and 0 (EXIT_READER_GONE); stdout is
        # pointed at devnull so the interpreter's final flush does not fail again
        import os
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return EXIT_READER_GONE


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
