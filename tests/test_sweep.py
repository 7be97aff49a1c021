"""Scenario sweeps: tidy table, physics of the scenarios, executors agree, errors."""

import dataclasses
import math
import time

import numpy as np
import pandas as pd
import pytest

from ridelab.analysis import evaluate
from ridelab.controllers import L2GainDesign, Passive
from ridelab.errors import ParameterError
from ridelab.models import driver_seat_half_car
from ridelab.models import signals as S
from ridelab.tuning import COST_SIGNALS
from ridelab.paper import PAPER_RHO
from ridelab.params import paper_parameters
from ridelab.tuning import (COLUMNS, ProcessExecutor, SerialExecutor, SweepInterrupted,
                            run_sweep)


@pytest.fixture(scope="module")
def table():
    return run_sweep(["B", "C"], [20.0, 30.0], ["passive", "lqg", "l2_paper", "l2_tuned"],
                     tuned_rho=PAPER_RHO, paper_rho=PAPER_RHO)


def test_table_is_tidy_and_complete(table):
    assert tuple(table.columns) == COLUMNS
    n_sig = len(S.TABLE4_INDICES) + 2 + len(COST_SIGNALS)
    assert len(table) == 2 * 2 * 4 * n_sig
    assert (table["status"] == "ok").all()
    keys = ["road_class", "speed_m_s", "controller", "signal"]
    assert not table.duplicated(keys).any()
    pas = table[table.controller == "passive"]
    no_force = [*S.CONTROL_INPUTS, "mean_power_front_w", "mean_power_rear_w"]
    ratios = pas[~pas.signal.isin(no_force)]["ratio_to_passive"]
    assert np.allclose(ratios.astype(float), 1.0, rtol=0, atol=0)
    assert (pas[pas.signal.isin(S.CONTROL_INPUTS)]["rms"] == 0).all()
    # the same rho designed twice: the tuned and the paper L2 rows coincide
    a = table[table.controller == "l2_paper"]["rms"].to_numpy()
    b = table[table.controller == "l2_tuned"]["rms"].to_numpy()
    assert np.array_equal(a, b)


def test_nominal_scenario_matches_a_direct_evaluation(table):
    plant = driver_seat_half_car(paper_parameters(), rear_delay="pade")
    ev = evaluate(plant, L2GainDesign(weights=PAPER_RHO).design(plant))
    row = table[(table.road_class == "B") & (table.speed_m_s == 20.0)
                & (table.controller == "l2_paper")].set_index("signal")
    for sig in S.TABLE4_INDICES:
        assert row.loc[sig, "rms"] == pytest.approx(ev.rms[sig], rel=1e-12)


def test_road_class_scales_rms_by_sqrt_roughness(table):
    # ISO 8608: class C has 4x the roughness Gd(n0) of class B; the road noise gain scales by
    # sqrt(4) = 2. Passive and the (redesigned) L2 loops are linear in it: RMS x 2 exactly
    # (the L2 gain is invariant to scaling w; the Padé states rescale by a similarity), so
    # their ratios to passive are unchanged. Tolerance 1e-5: gamma_min is found to rtol 1e-7
    # per design and the central gain at 1.01 gamma_min amplifies it (seen: 1.3e-6).
    # (the mean power is quadratic in the road: x 4, checked below)
    lin = table[table.controller.isin(["passive", "l2_paper"])
                & ~table.signal.str.startswith("mean_power")]
    b = lin[lin.road_class == "B"].set_index(["speed_m_s", "controller", "signal"])
    c = lin[lin.road_class == "C"].set_index(["speed_m_s", "controller", "signal"])
    nz = b["rms"] > 0
    assert np.allclose(c["rms"][nz] / b["rms"][nz], 2.0, rtol=1e-5, atol=0)
    r_b = b["ratio_to_passive"].dropna().astype(float)
    assert np.allclose(r_b, c["ratio_to_passive"].loc[r_b.index].astype(float), rtol=1e-5)
    # passive: the only change is the road-noise gain x 2, so each RMS doubles up to the
    # rounding of sqrt(c P c'), P from a Lyapunov solve: relative error <= 2 n eps kappa with
    # kappa = |c| |P| |c|' / (c P c') the quadratic form's condition number (head acceleration
    # cancels positions against velocities: kappa up to 3e7 here), times 4 for the solve and
    # the square root on both sides (measured 5e-9 .. 2.4e-8, kernel-dependent)
    from ridelab.analysis import state_covariance
    passive = table[table.controller == "passive"]
    for v in (20.0, 30.0):
        pb = passive[(passive.road_class == "B") & (passive.speed_m_s == v)]
        pc = passive[(passive.road_class == "C") & (passive.speed_m_s == v)]
        params = paper_parameters()
        road = dataclasses.replace(params.road, speed_m_s=v)
        cl = Passive().closed_loop(driver_seat_half_car(dataclasses.replace(params, road=road),
                                                       rear_delay="pade"))
        P = state_covariance(cl)
        for (_, rb), (_, rc) in zip(pb.iterrows(), pc.iterrows()):
            if rb["rms"] == 0 or rb["signal"] not in cl.output_names:
                continue
            c = cl.C[cl.index("output", rb["signal"])]
            kappa = (np.abs(c) @ np.abs(P) @ np.abs(c)) / (c @ P @ c)
            tol = 4 * 2 * cl.n_states * np.finfo(float).eps * kappa
            assert rc["rms"] / rb["rms"] == pytest.approx(2.0, rel=tol), (rb["signal"], tol)


def test_cost_rows_beside_the_comfort(table):
    """The mean power is quadratic in the road (x 4 from class B to C, to the same 1e-5 as the
    RMS); the tyre-force rows say whether 3 sigma reaches the static load: never for the
    passive car on class B, always for the paper's L2 (the passive rear tyre reaches it on
    class C at 30 m/s)."""
    l2 = table[table.controller == "l2_paper"].set_index(["road_class", "speed_m_s", "signal"])
    for v in (20.0, 30.0):
        for axle in ("front", "rear"):
            sig = f"mean_power_{axle}_w"
            assert l2.loc[("C", v, sig), "rms"] / l2.loc[("B", v, sig), "rms"] == \
                pytest.approx(4.0, rel=1e-5)
    tyres = table[table.signal.isin(["tyre_force_front_n", "tyre_force_rear_n"])]
    assert (tyres["three_sigma"] == 3 * tyres["rms"]).all()
    passive = tyres[tyres.controller == "passive"]
    assert not passive[passive.road_class == "B"]["limit_passed"].any()
    assert tyres[tyres.controller == "l2_paper"]["limit_passed"].all()
    assert (tyres["limit_passed"] == (tyres["three_sigma"] >= tyres["limit"])).all()


def test_processes_give_the_same_table(table):
    with ProcessExecutor(2) as ex:
        t2 = run_sweep(["B", "C"], [20.0, 30.0], ["passive", "lqg", "l2_paper", "l2_tuned"],
                       tuned_rho=PAPER_RHO, paper_rho=PAPER_RHO, executor=ex)
    pd.testing.assert_frame_equal(table, t2)


def test_redesign_per_scenario_changes_only_other_speeds():
    fixed = run_sweep(["B"], [20.0, 10.0], ["l2_paper"], redesign=False, paper_rho=PAPER_RHO)
    red = run_sweep(["B"], [20.0, 10.0], ["l2_paper"], redesign=True, paper_rho=PAPER_RHO)
    at20 = fixed.speed_m_s == 20.0
    assert np.array_equal(fixed[at20]["rms"].to_numpy(), red[at20]["rms"].to_numpy())
    assert not np.allclose(fixed[~at20]["rms"], red[~at20]["rms"])


def test_errors_and_command_output(tmp_path, capsys, monkeypatch):
    import json

    from ridelab import outputs
    from ridelab.cli import main
    with pytest.raises(ParameterError, match="road_classes"):
        run_sweep(["Z"], [20.0], ["passive"])
    with pytest.raises(ParameterError, match="speeds_m_s"):
        run_sweep(["B"], [-1.0], ["passive"])
    with pytest.raises(ParameterError, match="controllers"):
        run_sweep(["B"], [20.0], ["pid"])
    with pytest.raises(ParameterError, match="tuned_rho"):
        run_sweep(["B"], [20.0], ["l2_tuned"])
    with pytest.raises(ParameterError, match="paper_rho"):
        run_sweep(["B"], [20.0], ["l2_paper"])
    csv = tmp_path / "s.csv"
    argv = ["sweep", "--road-classes", "A", "--speeds", "15", "--controllers",
            "passive,l2_paper", "--out", str(csv), "--json"]
    assert main(argv) == 0
    out = json.loads(capsys.readouterr().out)
    back = pd.read_csv(csv)
    assert list(back.columns) == out["columns"] and len(back) == len(out["rows"]) == 36
    assert all(r["ratio_to_passive"] is None or math.isfinite(r["ratio_to_passive"])
               for r in out["rows"])
    # --out is written atomically: a write that fails keeps the previous table whole
    before = csv.read_bytes()

    def fail(*a, **k):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(outputs.os, "replace", fail)
    with pytest.raises(OSError):
        main(argv)
    assert csv.read_bytes() == before and not list(tmp_path.glob(".s.csv*"))


def test_a_saved_controller_is_one_gain_on_every_road(tmp_path):
    """A controller FILE in the sweep is evaluated as saved on every scenario: on its own
    road (class B, 20 m/s) it equals the L2 design made there, elsewhere it is the fixed
    gain (as redesign=False), not a redesign. A file of another vehicle is refused."""
    from ridelab.controllers import save_controller
    from ridelab.errors import PlantMismatchError
    from ridelab.models import ModelSetup
    params = paper_parameters()
    plant = driver_seat_half_car(params, rear_delay="pade")
    path = tmp_path / "l2.json"
    save_controller(L2GainDesign(weights=PAPER_RHO).design(plant), path, params,
                    "driver_seat_half_car")
    t = run_sweep(["B"], [20.0, 10.0], ["l2_paper", str(path)], paper_rho=PAPER_RHO)
    fixed = run_sweep(["B"], [20.0, 10.0], ["l2_paper"], redesign=False, paper_rho=PAPER_RHO)
    sig = t.signal.isin(S.TABLE4_INDICES)
    mine = t[(t.controller == str(path)) & sig].set_index(["speed_m_s", "signal"])["rms"]
    paper = t[(t.controller == "l2_paper") & sig].set_index(["speed_m_s", "signal"])["rms"]
    same = fixed[fixed.signal.isin(S.TABLE4_INDICES)].set_index(["speed_m_s", "signal"])["rms"]
    np.testing.assert_allclose(mine.loc[20.0], paper.loc[20.0], rtol=1e-12)
    np.testing.assert_allclose(mine.to_numpy(), same.to_numpy(), rtol=1e-12)
    other = tmp_path / "qc.json"
    from ridelab.controllers import Passive
    setup = ModelSetup.load("quarter_car")
    save_controller(Passive(), other, setup, "quarter_car", plant=setup.plant())
    with pytest.raises(PlantMismatchError, match="model"):
        run_sweep(["B"], [20.0], [str(other)])


def test_a_controller_period_adds_the_sampled_rms():
    """--sample-time-s: each signal's RMS with the controller held at T, the exact figure of
    ridelab.analysis.evaluate_sampled; passive is unchanged by sampling."""
    from ridelab.analysis import evaluate_sampled
    t = run_sweep(["B"], [20.0], ["passive", "l2_paper"], paper_rho=PAPER_RHO,
                  sample_time_s=0.01)
    plant = driver_seat_half_car(paper_parameters(), rear_delay="pade")
    held = evaluate_sampled(plant, L2GainDesign(weights=PAPER_RHO).design(plant), 0.01)
    l2 = t[(t.controller == "l2_paper") & t.signal.isin(S.TABLE4_INDICES)]
    for _, row in l2.iterrows():
        assert row["sampled_rms"] == pytest.approx(held.rms_intersample[row["signal"]],
                                                   rel=1e-9)
    pas = t[(t.controller == "passive") & t.signal.isin(S.TABLE4_INDICES)]
    assert (pas["sampled_rms"] == pas["rms"]).all()
    assert t[t.signal.isin(COST_SIGNALS)]["sampled_rms"].isna().all()
    with pytest.raises(ParameterError, match="sample_time_s"):
        run_sweep(["B"], [20.0], ["passive"], sample_time_s=0.0)


class _InterruptedAfter(SerialExecutor):
    """The serial executor, with a Ctrl-C right after the ``k``-th scenario is done."""

    def __init__(self, k):
        self.k = k

    def map_as_completed(self, fn, shared, items):
        if self.k == 0:
            raise KeyboardInterrupt
        for i, result in super().map_as_completed(fn, shared, items):
            yield i, result
            if i + 1 == self.k:
                raise KeyboardInterrupt


def test_an_interrupted_sweep_keeps_the_finished_scenarios(table):
    """Ctrl-C after 2 of the 4 scenarios: SweepInterrupted carries their rows, equal to the
    uninterrupted sweep's (the scenarios are independent; the progress callback saw them)."""
    seen = []
    with pytest.raises(SweepInterrupted) as exc:
        run_sweep(["B", "C"], [20.0, 30.0], ["passive", "lqg", "l2_paper", "l2_tuned"],
                  tuned_rho=PAPER_RHO, paper_rho=PAPER_RHO, executor=_InterruptedAfter(2),
                  progress=lambda done, total: seen.append((done, total)))
    kept = exc.value.table
    assert (exc.value.n_done, exc.value.n_scenarios) == (2, 4) and seen == [(1, 4), (2, 4)]
    assert "after 2 of 4 scenarios" in str(exc.value)
    assert tuple(kept.columns) == COLUMNS and len(kept) == len(table) // 2
    pd.testing.assert_frame_equal(kept, table.iloc[:len(kept)].reset_index(drop=True))
    # an interrupt before the first scenario keeps an empty table of the same columns
    with pytest.raises(SweepInterrupted) as none:
        run_sweep(["B"], [20.0], ["passive"], executor=_InterruptedAfter(0))
    assert none.value.n_done == 0 and tuple(none.value.table.columns) == COLUMNS


def test_processes_yield_every_scenario_once_as_it_is_done():
    """map_as_completed on worker processes: each item once, its result as fn gives it."""
    with ProcessExecutor(2) as ex:
        got = list(ex.map_as_completed(_square, None, list(range(7))))
    assert sorted(got) == [(i, i * i) for i in range(7)]


def _square(_shared, chunk):
    return [x * x for x in chunk]


def _mark(directory, chunk):
    """Leave a file per item run, after 0.2 s (so that items are still waiting when the
    first one is done)."""
    time.sleep(0.2)
    for x in chunk:
        (directory / f"{x}.ran").touch()
    return list(chunk)


def test_closing_map_as_completed_cancels_the_items_not_started(tmp_path):
    """One worker, seven items: the first result taken, the iterator closed. The pool then
    runs only what it had already handed to its worker: the finished item, the running one
    and the call queue's max_workers + 1 = 2 (concurrent.futures' EXTRA_QUEUED_CALLS), not
    the seven (without the cancellation all seven run: checked by removing it). A marker
    task sent afterwards runs after whatever was left, so the count is final when it
    returns."""
    with ProcessExecutor(1) as ex:
        it = ex.map_as_completed(_mark, tmp_path, list(range(7)))
        next(it)
        it.close()
        ex.map_chunks(_square, None, [[0]])          # FIFO: after every item still queued
        ran = sorted(p.name for p in tmp_path.glob("*.ran"))
    assert 1 <= len(ran) <= 4, ran
