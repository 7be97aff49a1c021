"""Shared fixtures, and the markers of the suite (registered in pyproject.toml):

``numerics``  the answer depends on floating-point linear algebra (designs, Riccati and
              Lyapunov solutions, structure tests, filters, simulations, metrics, models,
              tuning). ``.ci/run`` runs this subset again under other OpenBLAS kernels
              (OPENBLAS_CORETYPE). Every test module is in it except those named in
              NOT_NUMERICS below: a new module of numerical tests needs no edit here; a new
              module of plumbing tests (CLI, report layout, packaging) is added to NOT_NUMERICS.
``slow``      more than a few seconds (above ~2.5 s on a 2-core machine, measured with
              ``pytest --durations=40``): the tests named in SLOW and every test that uses a
              fixture named in SLOW_FIXTURES. ``-m "not slow"`` leaves them out.
``browser``   opens the HTML report in Debian's chromium (set in test_html_report.py).
"""

import atexit
import fcntl
import gc
import os
from pathlib import Path

import pytest

TESTS = Path(__file__).resolve().parent

#: Cyclic garbage collector of the test session. A worker holds 0.4-0.9 million long-lived
#: objects (the libraries it imported, the collected tests, the shared fixtures), and each
#: full collection walks all of them: with CPython's default thresholds (700, 10, 10) the two
#: workers spent 8.3 s of the suite's ~165 CPU-s in the collector (measured with
#: ``gc.callbacks``). A first generation of GC_THRESHOLD_0 allocations, and the objects alive
#: after collection frozen (``gc.freeze``: left out of the walks, as they live to the end of
#: the session), took it to 4.2 s. Garbage made by the tests is still collected; no test
#: depends on when. Both are undone when the session ends (pytest_unconfigure), so a process
#: that runs pytest in-process keeps its own collector.
GC_THRESHOLD_0 = 10_000
_GC_THRESHOLD_BEFORE = gc.get_threshold()

#: Test modules outside the numerics subset: command-line plumbing, report and HTML layout,
#: plotting, file formats, the README and the packaging/layering checks.
NOT_NUMERICS = frozenset({
    "test_cli", "test_dependencies", "test_html_report", "test_layers", "test_params",
    "test_plotting", "test_readme", "test_report", "test_storage", "test_worker_lifetime",
    "test_cli_validation", "test_outputs", "test_plant_fingerprint", "test_cli_outputs",
    "test_docs", "test_cli_models", "test_cli_road", "test_cli_sampled",
    "test_cli_every_model", "test_cli_limits", "test_cli_tune_model", "test_cli_limits_models",
})

#: Slow tests, as "module.py::function" (every parametrized case of the function is slow).
SLOW = frozenset({
    "test_cli_outputs.py::test_head_in_a_pipefail_shell_exits_0",
    "test_docs.py::test_controller_from_matlab_example",
    "test_docs.py::test_docs_build_without_warnings",
    "test_docs.py::test_getting_started_example",
    "test_docs.py::test_my_vehicle_example",
    "test_docs.py::test_sweep_on_dask_example",
    "test_iso2631.py::test_weighted_exact_psd_equals_weighted_rms_of_long_simulations",
    "test_l2.py::test_riccati_lower_bound_at_x_blowup",
    "test_l2.py::test_riccati_random_weightings_verify",
    "test_l2_problem.py::test_ga_fitness_and_l2_design_agree_on_random_weightings",
    "test_optimal.py::test_no_l2_design_beats_the_bound",
    "test_sampled_design.py::test_sampled_l2_design_beats_the_continuous_design_at_10_ms",
    "test_sampled_hinf.py::test_exact_design_on_the_papers_plant_at_10_ms",
    "test_sampled_hinf.py::test_bounds_of_the_papers_design_without_intra_period_at_10_ms",
    "test_tuning.py::test_interrupted_and_resumed_run_equals_uninterrupted",
    "test_tuning.py::test_same_seed_same_result_serial_processes_and_dask",
    "test_cli_road.py::test_frf_plot_renders_with_units_on_the_axes",
    "test_cli_tune_model.py::test_tune_on_the_full_car_with_seat_and_driver",
    "test_tune_model.py::test_the_papers_problem_on_its_packaged_model_has_the_papers_fitness",
})

#: Fixtures that take more than a few seconds to build; the tests that use them are slow.
SLOW_FIXTURES = frozenset({
    "model_designs",  # an L2 and an LQG design on two builder models (test_cli_every_model.py)
    "quick_report",   # ``reproduce --quick`` (test_report.py, test_html_report.py): ~12 s
    "random_lmi",     # five random weightings solved by the LMI route (test_l2.py): ~7 s
    "records",        # seeded records under three OpenBLAS kernels (test_reproducibility.py)
    "sdp_case",       # the covariance SDP solved once (test_lmi_certificate.py): ~6 s
    "every_controller",  # a GA run, the LQG, L2 and optimal designs (test_road_states.py): ~5 s
    "full_car_designs",  # four full-car designs and their LMIs (test_l2_full_car.py)
    "qc_dir",         # ``tune --model quarter_car``, a GA of 32 designs (test_cli_tune_model.py)
})


#: Modules scheduled first, longest first: under ``--dist loadfile`` a module runs on one
#: worker, and a long one left to the end keeps that worker busy while the others wait.
#: Longest-processing-time-first (pyproject's ``--no-loadscope-reorder`` keeps this order;
#: xdist's default orders modules by their number of tests). Seconds per module, summed from
#: ``pytest -n 0 --durations=0`` with one BLAS thread (as a worker runs) on a 2-core machine:
#: docs 20, l2 17, report 9, lmi_certificate 8, html_report 8, structure 6, cli_outputs 6,
#: l2_full_car 6, cli_validation 5, tuning 5, plotting 5, simulation 4, reproducibility 4,
#: cli_every_model 4; the rest follow in file order (< 3.5 s each). html_report waits for the
#: report that test_report's worker builds (quick_report): xdist hands a worker its next
#: module when two tests of the current one are left, so html_report is placed where that
#: report is done by the time it starts, not where its own length would put it.
LONGEST_FIRST = (
    "test_docs", "test_l2", "test_report", "test_lmi_certificate", "test_structure",
    "test_cli_outputs", "test_html_report", "test_l2_full_car", "test_cli_validation",
    "test_tuning", "test_plotting", "test_simulation", "test_reproducibility",
    "test_cli_every_model",
)


def pytest_xdist_auto_num_workers(config):
    """``-n auto``: one worker per CPU this process may run on (its affinity mask, which a
    container limits, rather than the host's CPU count)."""
    return max(1, len(os.sched_getaffinity(0)))


def pytest_configure(config):
    """The collector's first generation for the session (GC_THRESHOLD_0).

    Under ``-n N`` the N workers share the CPUs: each runs ``cpus // N`` BLAS and OpenMP
    threads (one on this 2-core machine), as ridelab's own worker pools do
    (:data:`ridelab.tuning.THREAD_VARIABLES`), and so do the processes its tests start. N
    workers each running OpenBLAS's default of one thread per CPU oversubscribe the cores:
    measured here, the suite took 107 s that way and 91 s this way. A variable the caller
    has set is left as it is, and so are the pools it governs. Results do not depend on the
    thread count (``test_reproducibility.py`` runs a record under two counts).

    Done in each worker, not in the process that starts them: that one then starts them
    without importing ridelab (0.5 s before the first worker starts). A worker has loaded
    its BLAS by the time it can read the names, so its own pools are limited at run time
    (threadpoolctl) and the variables are set for the processes it starts."""
    gc.set_threshold(GC_THRESHOLD_0, *_GC_THRESHOLD_BEFORE[1:])
    workerinput = getattr(config, "workerinput", None)
    if workerinput is None or int(workerinput.get("workercount", 1)) < 2:
        return
    from threadpoolctl import threadpool_limits

    from ridelab.tuning import THREAD_VARIABLES

    threads = max(1, len(os.sched_getaffinity(0)) // int(workerinput["workercount"]))
    unset = [name for name in THREAD_VARIABLES if name not in os.environ]
    for name in unset:
        os.environ[name] = str(threads)
    if "OPENBLAS_NUM_THREADS" in unset and "MKL_NUM_THREADS" in unset:
        threadpool_limits(threads, user_api="blas")
    if "OMP_NUM_THREADS" in unset:
        threadpool_limits(threads, user_api="openmp")


def pytest_collection_finish(session):
    """The objects alive once the tests are collected live to the end: out of the collector's
    walks from here on (GC_THRESHOLD_0)."""
    gc.collect()
    gc.freeze()


def pytest_unconfigure(config):
    """Every object frozen for the interpreter's exit, so that the exit does not walk them
    (measured: a process that has imported what the suite imports exits in 0.04 s instead
    of 0.36 s; the last worker took 1.3 s to exit after its last test, and the run waits for
    it). A pytest-xdist worker exists for the session only: frozen now (unfreezing first
    costs that walk again, measured 1.2 s). Any other process may go on after running pytest
    in-process: its collector is given back as it was (GC_THRESHOLD_0), and frozen at exit."""
    if hasattr(config, "workerinput"):
        gc.freeze()
        return
    gc.unfreeze()
    gc.set_threshold(*_GC_THRESHOLD_BEFORE)
    atexit.register(gc.freeze)


def _check_lists(items):
    """A name in the lists above that no longer exists is an error, not a silent no-op."""
    missing = [f"{m}.py" for m in sorted(NOT_NUMERICS | set(LONGEST_FIRST))
               if not (TESTS / f"{m}.py").exists()]
    modules = {item.module.__name__.rpartition(".")[2]: item.module
               for item in items if getattr(item, "module", None) is not None}
    for entry in sorted(SLOW):
        file, _, func = entry.partition("::")
        if not (TESTS / file).exists():
            missing.append(entry)
        elif file[:-3] in modules and not hasattr(modules[file[:-3]], func):
            missing.append(entry)
    if missing:
        raise pytest.UsageError("tests/conftest.py names tests that do not exist (update "
                                "NOT_NUMERICS / SLOW): " + ", ".join(missing))


@pytest.hookimpl(tryfirst=True)   # before -m/-k deselect on the markers
def pytest_collection_modifyitems(config, items):
    _check_lists(items)
    rank = {m: i for i, m in enumerate(LONGEST_FIRST)}
    items.sort(key=lambda item: rank.get(Path(str(item.path)).stem, len(rank)))  # stable
    for item in items:
        path = Path(str(item.path))
        module = path.stem
        if module.startswith("test_") and module not in NOT_NUMERICS:
            item.add_marker(pytest.mark.numerics)
        func = getattr(item, "originalname", None) or item.name
        if f"{path.name}::{func}" in SLOW or SLOW_FIXTURES & set(
                getattr(item, "fixturenames", ())):
            item.add_marker(pytest.mark.slow)


@pytest.fixture(scope="session")
def params():
    """The seed paper's preset (Tables 1-3, class B, 20 m/s)."""
    from ridelab.params import paper_parameters
    return paper_parameters()


@pytest.fixture(scope="session")
def plant(params):
    """The 22-state minimal 9-DOF plant with the Padé rear delay (the paper's)."""
    from ridelab.models import driver_seat_half_car
    return driver_seat_half_car(params, rear_delay="pade")


@pytest.fixture(scope="session")
def l2_loop(params):
    """The paper's L2 design at its rho on the 22-state plant: (plant, controller)."""
    from ridelab.controllers import L2GainDesign
    from ridelab.models import driver_seat_half_car
    from ridelab.paper import PAPER_RHO
    plant = driver_seat_half_car(params)
    return plant, L2GainDesign(weights=PAPER_RHO).design(plant)


@pytest.fixture(scope="session")
def l2_filter_model(l2_loop):
    """Estimation model of the paper's L2 loop (dt 0.01 s, the paper's inferred sensor
    noise), shared by the filter-engine tests."""
    from ridelab.estimation import closed_loop_model
    plant, controller = l2_loop
    return closed_loop_model(plant, controller, 0.01, "paper_inferred")


def _once_per_run(request, tmp_path_factory, name: str, build) -> Path:
    """``build(path)`` once per test run, shared by every pytest-xdist worker: the first to
    ask builds ``path`` under a lock in the folder the workers of this run share; the others
    wait and use it."""
    worker_root = tmp_path_factory.getbasetemp()
    run_uid = getattr(request.config, "workerinput", {}).get("testrunuid")
    shared = worker_root.parent if run_uid else worker_root
    out = shared / f"{name}-{run_uid or 'serial'}"
    with open(shared / f"{name}-{run_uid or 'serial'}.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        done = out.with_name(out.name + ".done")
        if not done.exists():
            build(out)
            done.write_text("ok")
    return out


@pytest.fixture(scope="session")
def quick_report(tmp_path_factory, request):
    """``ridelab reproduce --quick`` once per test run, shared by test_report.py and
    test_html_report.py (and by the workers of pytest-xdist)."""
    import ridelab.paper as report_mod
    return _once_per_run(request, tmp_path_factory, "quick-report",
                         lambda out: report_mod.reproduce(out, quick=True))


@pytest.fixture(scope="session")
def paper_lmi_designs(tmp_path_factory, request, plant):
    """``L2GainDesign(weights=PAPER_RHO, weighting=w, method="lmi").design(plant)`` for both
    readings of eq (55), once per test run (Clarabel, ~0.75 s a solve), a FastPoleWarning an
    error; with what the design's LMI (54) returned and the raw answer of its solve, which
    test_l2.py and test_lmi_certificate.py read instead of solving the same LMI again;
    shared by the workers (pickled). Returns {weighting: dict(design=, lmi=, scaled=,
    answer=)}."""
    import pickle
    import warnings

    def build(path):
        from ridelab.controllers import FastPoleWarning, L2GainDesign
        from ridelab.controllers import _hinf_lmi as hinf_lmi   # to record the LMI's answer
        from ridelab.controllers import _l2 as l2
        from ridelab.paper import PAPER_RHO
        real_solve, real_lmi, out = hinf_lmi._solve, l2.hinf_state_feedback_lmi, {}
        for weighting in ("quadratic", "literal"):
            seen = {}

            def solve(data, solver, tol, seen=seen):
                seen["scaled"], seen["answer"] = data, real_solve(data, solver, tol)
                return seen["answer"]

            def lmi(*args, seen=seen, **kwargs):
                seen["lmi"] = real_lmi(*args, **kwargs)
                return seen["lmi"]

            hinf_lmi._solve, l2.hinf_state_feedback_lmi = solve, lmi
            try:
                with warnings.catch_warnings():
                    warnings.simplefilter("error", FastPoleWarning)
                    design = L2GainDesign(weights=PAPER_RHO, weighting=weighting,
                                          method="lmi").design(plant)
            finally:
                hinf_lmi._solve, l2.hinf_state_feedback_lmi = real_solve, real_lmi
            out[weighting] = dict(design=design, **seen)
        path.write_bytes(pickle.dumps(out))

    return pickle.loads(_once_per_run(request, tmp_path_factory, "paper-lmi",
                                      build).read_bytes())


#: The optimal designer's problem of the report (driver RMS, vehicle <= passive, the paper's
#: RMS forces), as test_optimal.py and test_lmi_certificate.py use it.
OPTIMAL_CASE = ("driver", "passive", "vehicle<=passive,force<=265.79,390.68")


@pytest.fixture(scope="session")
def optimal_driver_case(tmp_path_factory, request, plant):
    """``OptimalDesign(*OPTIMAL_CASE, verify=True).solve(plant)`` once per test run, with the
    scaled problem and the raw answer of its covariance SDP (Clarabel, ~4 s: the cost of the
    solve), which test_lmi_certificate.py feeds back to the certificate; shared by the
    workers (pickled). Returns dict(result=, scaled=, answer=)."""
    import pickle

    def build(path):
        from ridelab.controllers import OptimalDesign
        from ridelab.controllers import _optimal as optimal   # to record the SDP's answer
        real, seen = optimal._solve_covariance_sdp, {}

        def recording(sp, solver, tol):
            seen["scaled"], seen["answer"] = sp, real(sp, solver, tol)
            return seen["answer"]

        optimal._solve_covariance_sdp = recording
        try:
            result = OptimalDesign(*OPTIMAL_CASE, verify=True).solve(plant)
        finally:
            optimal._solve_covariance_sdp = real
        path.write_bytes(pickle.dumps(dict(result=result, **seen)))

    return pickle.loads(_once_per_run(request, tmp_path_factory, "optimal-driver",
                                      build).read_bytes())
