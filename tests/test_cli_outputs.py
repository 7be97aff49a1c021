"""Command-line outputs: a simulate CSV that ``pandas.read_csv`` reads as it is (metadata in
``FILE.csv.json``; files written with the metadata as a first ``#`` line still read back);
human tables with units unless --json; --out writes instead of printing; a reader that
closes stdout early ends the command quietly; progress on stderr that --quiet silences."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import ridelab
from ridelab import cli
from ridelab.cli import EXIT_READER_GONE, _Heartbeat, main
from ridelab.errors import DataError
from ridelab.models import signals as S
from ridelab.paper import PAPER_RHO
from ridelab.simulation import SimulationResult
from ridelab.tuning import COST_SIGNALS, run_sweep

SRC = str(Path(ridelab.__file__).resolve().parents[1])


def run(capsys, *argv):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


SIM = ["simulate", "--duration", "0.3", "--seeds", "2", "--signals",
       "head_acc_m_s2,sws_front_m", "--quiet"]


# -- the simulate CSV -----------------------------------------------------------------------
def test_simulate_csv_reads_with_plain_read_csv_and_its_metadata_is_beside_it(capsys, tmp_path):
    path = tmp_path / "f.csv"
    code, out, err = run(capsys, *SIM, "--out", path)
    assert code == 0 and out == ""                      # --out: the table is not printed
    assert f"wrote {path}" in err and "f.csv.json" in err
    frame = pd.read_csv(path)
    assert list(frame.columns) == ["seed", "time_s", "head_acc_m_s2", "sws_front_m"]
    assert len(frame) == 2 * 30 and frame["seed"].tolist() == [1] * 30 + [2] * 30
    meta = json.loads((tmp_path / "f.csv.json").read_text())
    assert meta["format"] == "ridelab-simulation-csv/1" and meta["csv"] == "f.csv"
    assert meta["seeds"] == [1, 2] and meta["metadata"]["controller"] == "passive"
    assert meta["csv_bytes"] == path.stat().st_size and meta["rows"] == 60
    back = SimulationResult.from_csv(path)
    # 17 significant digits: the file holds the doubles exactly
    np.testing.assert_array_equal(back["head_acc_m_s2"].ravel(), frame["head_acc_m_s2"])
    assert back.metadata["noise"] == "exact"
    # with --json the JSON is printed too (asked for), and names the file
    code, out, _ = run(capsys, *SIM, "--out", path, "--json")
    assert code == 0 and json.loads(out)["out"] == str(path)


def _old_form(result: SimulationResult, path: Path) -> None:
    """A CSV as ridelab wrote it before the metadata moved to its own file: one line
    ``# ridelab-simulation {json}``, then the table."""
    header = {"metadata": dict(result.metadata), "seeds": result.seeds.tolist(),
              "signals": list(result.signal_names)}
    with open(path, "w", newline="") as fh:
        fh.write("# ridelab-simulation " + json.dumps(header) + "\n")
        result.to_pandas().to_csv(fh, index=False, float_format="%.17g")


def test_a_csv_of_the_earlier_form_still_reads_back(tmp_path):
    new = tmp_path / "new.csv"
    main(SIM + ["--out", str(new)])
    res = SimulationResult.from_csv(new)
    old = tmp_path / "old.csv"
    _old_form(res, old)
    assert not SimulationResult.metadata_path(old).exists()
    again = SimulationResult.from_csv(old)
    np.testing.assert_array_equal(again.series, res.series)
    np.testing.assert_array_equal(again.seeds, res.seeds)
    assert dict(again.metadata) == dict(res.metadata)
    # the earlier form is what pandas needed comment="#" for
    assert pd.read_csv(old, comment="#").equals(pd.read_csv(new))


def test_a_table_and_a_metadata_file_of_different_runs_are_refused(tmp_path):
    a, b = tmp_path / "a.csv", tmp_path / "b.csv"
    main(SIM + ["--out", str(a)])
    main(SIM + ["--out", str(b), "--duration", "0.5"])
    SimulationResult.metadata_path(b).replace(SimulationResult.metadata_path(a))
    with pytest.raises(DataError, match="different runs"):
        SimulationResult.from_csv(a)
    SimulationResult.metadata_path(a).unlink()
    with pytest.raises(DataError, match="not a ridelab simulation CSV.*a.csv.json"):
        SimulationResult.from_csv(a)


# -- human tables unless --json --------------------------------------------------------------
COMMANDS = {
    "analyze": ["analyze"],
    "structure": ["structure"],
    "design l2": ["design", "l2"],
    "design lqg": ["design", "lqg"],
    "estimate": ["estimate", "--seeds", "1", "--duration", "1"],
    "estimate feedback": ["estimate", "--seeds", "1", "--duration", "1",
                          "--control-from-estimate"],
    "sweep": ["sweep", "--road-classes", "B", "--speeds", "20", "--controllers", "passive"],
    "simulate": ["simulate", "--duration", "0.3", "--quiet"],
}
#: A unit each command's table shows (structure's counts have none: its modes are named).
UNITS = {"structure": "hidden_modes", "design l2": "gamma_min", "design lqg": "states"}


def _is_json(text: str) -> bool:
    try:
        json.loads(text)
    except ValueError:
        return False
    return True


@pytest.mark.parametrize("name", sorted(COMMANDS))
def test_human_table_by_default_and_json_only_when_asked(capsys, name):
    code, out, _ = run(capsys, *COMMANDS[name])
    assert code == 0 and out.strip() and not _is_json(out)
    assert UNITS.get(name, "m/s^2") in out
    code, out, _ = run(capsys, *COMMANDS[name], "--json")
    assert code == 0 and isinstance(json.loads(out), dict)


def test_design_optimal_prints_a_table(capsys):
    """(Its --json is tested in test_cli.py; one solve here.)"""
    code, out, _ = run(capsys, "design", "optimal")
    assert code == 0 and not _is_json(out) and "status optimal" in out
    assert "head_acc_m_s2" in out and "m/s^2" in out and "constraint" in out


def test_sweep_out_writes_the_table_instead_of_printing_it(capsys, tmp_path):
    csv = tmp_path / "s.csv"
    code, out, err = run(capsys, *COMMANDS["sweep"], "--out", csv)
    assert code == 0 and out == "" and f"wrote {csv}" in err
    assert len(pd.read_csv(csv)) == 18      # 1 scenario x 1 controller x (14 + 4 cost rows)
    code, out, _ = run(capsys, *COMMANDS["sweep"], "--out", csv, "--json")
    assert code == 0 and json.loads(out)["csv"] == str(csv)


def test_tune_prints_a_summary_unless_json(capsys, tmp_path):
    argv = ["tune", "--generations", "0", "--population", "4", "--workers", "1", "--quiet"]
    code, out, _ = run(capsys, *argv, "--out", tmp_path / "a")
    assert code in (0, 1) and "best rho:" in out and "m/s^2" in out and not _is_json(out)
    code, out, _ = run(capsys, *argv, "--out", tmp_path / "b", "--json")
    assert code in (0, 1) and len(json.loads(out)["best_rho"]) == 9


# -- a reader that goes away -----------------------------------------------------------------
@pytest.mark.parametrize("argv", [["params"], ["analyze", "--json"]])
def test_a_reader_closing_stdout_early_ends_the_command_quietly(argv):
    """The read end of the pipe is closed before the command writes (it is still
    importing), so its first write meets a closed pipe: EPIPE, as under ``| head``."""
    env = {**os.environ, "PYTHONPATH": SRC}
    proc = subprocess.Popen([sys.executable, "-m", "ridelab", *argv], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, env=env)
    proc.stdout.close()
    err = proc.stderr.read().decode()
    assert proc.wait(timeout=120) == EXIT_READER_GONE == 0
    assert "Traceback" not in err and "BrokenPipe" not in err and "Exception ignored" not in err


def test_head_in_a_pipefail_shell_exits_0():
    """``ridelab ... | head -1`` with more output than the pipe holds (64 KiB): the command
    meets the closed pipe mid-output and still ends with status 0, saying nothing."""
    env = {**os.environ, "PYTHONPATH": SRC}
    speeds = ",".join(str(v) for v in range(5, 15))          # 8 x 10 x 18 rows, ~150 KB
    cmd = (f"set -o pipefail; {sys.executable} -m ridelab sweep --road-classes A,B,C,D,E,F,G,H "
           f"--speeds {speeds} --controllers passive | head -1")
    done = subprocess.run(["bash", "-c", cmd], capture_output=True, env=env, timeout=300)
    assert done.returncode == 0, done.stderr
    assert done.stdout.decode().split() == ["road_class", "speed_m_s", "controller", "signal",
                                            "unit", "rms", "passive_rms", "ratio_to_passive",
                                            "three_sigma", "limit", "limit_passed",
                                            "sampled_rms", "status"]
    assert done.stderr.decode() == ""


# -- progress ----------------------------------------------------------------------------------
SLOW_CALLS = {
    "sweep": (COMMANDS["sweep"], "ridelab.tuning", "run_sweep"),
    "estimate": (COMMANDS["estimate"], "ridelab.estimation", "compare_filters"),
    "analyze": (["analyze"], "ridelab.analysis", "stationary_rms"),
    "design l2": (["design", "l2"], "ridelab.controllers", "L2GainDesign"),
}


#: Heartbeat period of the progress tests [s], and how many periods a quiet call lasts.
BEAT_S, QUIET_BEATS = 0.01, 10


@pytest.mark.parametrize("name", sorted(SLOW_CALLS))
def test_progress_while_a_long_call_runs_and_quiet_silences_it(capsys, monkeypatch, name):
    """The heartbeat is made fast (every BEAT_S) and the library call slow: it lasts until
    the heartbeat has said "running for" (at most 60 s), so that line comes while the call
    runs, and the "done in" line after it; with --quiet the call lasts QUIET_BEATS periods
    and nothing is said."""
    import importlib
    import threading

    from ridelab import cli
    argv, module, attr = SLOW_CALLS[name]
    mod = importlib.import_module(module)
    real, real_say = getattr(mod, attr), cli._say
    beat, quiet = threading.Event(), [False]

    def say(msg):
        real_say(msg)
        if "running for" in msg:
            beat.set()

    def slow(*args, **kwargs):
        if quiet[0]:
            time.sleep(QUIET_BEATS * BEAT_S)
        else:
            assert beat.wait(60), "no heartbeat within 60 s"
        return real(*args, **kwargs)

    monkeypatch.setattr(mod, attr, slow)
    monkeypatch.setattr(cli, "_say", say)
    monkeypatch.setattr(_Heartbeat, "EVERY_S", BEAT_S)
    code, _, err = run(capsys, *argv)
    assert code == 0 and f"ridelab: {name}: running for" in err
    assert err.index("running for") < err.index(f"ridelab: {name}: done in")
    quiet[0] = True
    code, _, err = run(capsys, *argv, "--quiet")
    assert code == 0 and err == ""


def test_a_short_call_says_nothing(capsys):
    code, _, err = run(capsys, "analyze")
    assert code == 0 and err == ""


#: The interrupted sweep's scenarios: class A at 10 speeds, each designing l2_paper anew.
SWEEP_SPEEDS = [float(v) for v in range(5, 15)]
SWEEP_CONTROLLERS = ["passive", "l2_paper"]


def test_ctrl_c_in_a_sweep_writes_exactly_the_finished_scenarios(tmp_path, monkeypatch,
                                                                 capsys):
    """A real SIGINT as the progress line says that the first scenario is done: ``--out``
    holds that scenario's rows, equal to the library's sweep of it, the JSON says how many
    of the scenarios were done, exit 130. (The same path keeps the finished scenarios of a
    sweep on worker processes, and on a SIGTERM, as simulate's signal tests show for it.)"""
    before = signal.signal(signal.SIGINT, signal.default_int_handler)   # as from a terminal
    said = []

    def say(line):
        said.append(line)
        if " scenarios done" in line:
            os.kill(os.getpid(), signal.SIGINT)

    monkeypatch.setattr(cli._ScenarioCount, "EVERY_S", 0.0)   # a line for every scenario
    monkeypatch.setattr(cli, "_say", say)
    path = tmp_path / "sweep.csv"
    try:
        code = main(["sweep", "--road-classes", "A",
                     "--speeds", ",".join(f"{v:g}" for v in SWEEP_SPEEDS),
                     "--controllers", ",".join(SWEEP_CONTROLLERS), "--out", str(path),
                     "--json"])
    finally:
        signal.signal(signal.SIGINT, before)
    assert code == 130, said
    assert said[0] == f"ridelab: sweep: 1 of {len(SWEEP_SPEEDS)} scenarios done"
    assert f"after 1 of {len(SWEEP_SPEEDS)} scenarios; keeping the 1 finished scenario(s)" \
        in said[1]
    data = json.loads(capsys.readouterr().out)
    assert data["interrupted"] and data["scenarios"] == {"done": 1,
                                                         "requested": len(SWEEP_SPEEDS)}
    kept = pd.read_csv(path)
    full = run_sweep(["A"], SWEEP_SPEEDS[:1], SWEEP_CONTROLLERS, paper_rho=PAPER_RHO)
    assert len(kept) == len(full) == len(SWEEP_CONTROLLERS) * (
        len(S.TABLE4_INDICES + S.CONTROL_INPUTS) + len(COST_SIGNALS))
    for column in ("road_class", "speed_m_s", "controller", "signal", "status"):
        assert list(kept[column]) == list(full[column]), column
    # the CSV holds every digit (the same design, in the same process)
    np.testing.assert_array_equal(kept["rms"], full["rms"].astype(float))
