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


def _controller(name: str, params):
    from .controllers import Passive
    if name == "passive":
        return Passive()
    raise ParameterError("ridelab", "--controller", "'passive' (the L2 and LQG designers "
                         "are not built in this version)", name)


def _closed_loop(args, params):
    from .models import driver_seat_half_car
    plant = driver_seat_half_car(params)
    return _controller(args.controller, params).closed_loop(plant)


# -- commands -----------------------------------------------------------------------------
def cmd_analyze(args) -> int:
    from .analysis import stationary_rms
    from .models.signals import SIGNALS, unit_of
    params = _load_params(args)
    closed = _closed_loop(args, params)
    rms = stationary_rms(closed, list(SIGNALS))
    out = {"controller": args.controller, "method": "lyapunov",
           "rear_delay": closed.meta["rear_delay"],
           "road": dataclasses.asdict(params.road), "rms": rms,
           "units": {k: unit_of(k) for k in rms}}
    text = "\n".join(f"{k:22s} {v:12.6g} {unit_of(k)}" for k, v in rms.items())
    _emit(out, args.json, f"stationary RMS, controller {args.controller}, "
                          f"road class {params.road.iso_class} at {params.road.speed_m_s:g} m/s\n"
                          + text)
    return 0


def cmd_structure(args) -> int:
    from .analysis.structure import DEFAULT_TOL, structure_report
    params = _load_params(args)
    tol = DEFAULT_TOL if args.tol is None else args.tol
    rep = structure_report(params, tol=tol)
    out = {form: r.to_dict() for form, r in rep.items()}
    out["tol"] = tol
    text = "\n".join(
        f"{form:10s} states {r.n_states}  ctrb_u {r.ctrb_u}  ctrb_w {r.ctrb_w}  obsv {r.obsv}  "
        f"hidden_modes {r.hidden_modes}" for form, r in rep.items())
    _emit(out, args.json, text + "\n\n" + rep["paper_form"].explanation)
    return 0


def cmd_simulate(args) -> int:
    from .simulation import simulate
    params = _load_params(args)
    closed = _closed_loop(args, params)
    seeds = list(range(args.seed, args.seed + args.seeds))
    signals = args.signals.split(",") if args.signals else None
    result = simulate(closed, duration_s=args.duration, dt_s=args.dt, seeds=seeds,
                      signals=signals, noise=args.noise,
                      progress=None if args.quiet else _say)
    if args.out:
        result.to_csv(args.out)
        _say(f"wrote {args.out}")
    rms = result.rms()
    out = {"controller": args.controller, "seeds": seeds, "duration_s": args.duration,
           "dt_s": args.dt, "out": args.out,
           "rms": {k: [float(x) for x in v] for k, v in rms.items()}}
    _emit(out, args.json, "\n".join(f"{k:22s} " + " ".join(f"{x:.5g}" for x in v)
                                    for k, v in rms.items()))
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
    a.add_argument("--controller", default="passive", help="passive (default)")
    a.add_argument("--json", action="store_true", help="JSON on stdout")
    a.set_defaults(func=cmd_analyze)

    s = sub.add_parser("structure", help="controllability, observability and hidden modes")
    _add_params_options(s)
    s.add_argument("--tol", type=float, help="relative tolerance of the modal tests")
    s.add_argument("--json", action="store_true", help="JSON on stdout")
    s.set_defaults(func=cmd_structure)

    m = sub.add_parser("simulate", help="time-domain runs over seeds")
    _add_params_options(m)
    m.add_argument("--controller", default="passive")
    m.add_argument("--duration", type=float, default=100.0, help="[s] (default 100)")
    m.add_argument("--dt", type=float, default=0.01, help="sample time [s] (default 0.01)")
    m.add_argument("--seed", type=int, default=1, help="first seed (default 1)")
    m.add_argument("--seeds", type=int, default=1, help="number of seeds (default 1)")
    m.add_argument("--signals", help="comma-separated signal names (default: all)")
    m.add_argument("--noise", choices=["exact", "zoh"], default="exact",
                   help="noise discretisation (default exact)")
    m.add_argument("--out", metavar="FILE.csv", help="write the time series to CSV")
    m.add_argument("--quiet", action="store_true", help="no progress messages")
    m.add_argument("--json", action="store_true")
    m.set_defaults(func=cmd_simulate)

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


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
