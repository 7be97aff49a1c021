"""GA tuning of the L2 weights (Section 3.2, eqs 57-58, on the paper's car or any model), the linear-state-feedback bound,
executors, checkpoints, scenario sweeps, and the resolver that turns a controller name, a
saved controller or a tuning run into a controller on its recorded vehicle
(:func:`resolve_controller`).

Index
-----
TuningProblem           The GA's problem: plant, weighted outputs, search bounds and optional
                        extra constraints (module docstring).
SearchBounds            Bounds of rho_1..rho_N (one per weighted output, in their order; the
                        paper's: eq 55 order); the GA searches log10(rho) in [lower, upper].
FitnessData             Everything one fitness evaluation needs, as arrays (picklable, no
                        closures).
load_bounds             ``"paper"`` (the paper's ranges, Section 3.2), ``"wide"`` (default:
                        1e-3..1e8 per weight, rho_1 = 1) or a TOML/JSON file with ``lower``
                        and ``upper`` (9 numbers each).
evaluate_candidate      Design the L2 gain for ``rho`` (Riccati route) and evaluate it (one
                        Lyapunov solve).
candidate_summary       The weighted outputs and forces of a candidate record on any model,
                        their ratios to passive, whether eq (58) generalised holds (every
                        weighted output strictly below passive) and the force budget (the
                        paper's car: :func:`table4_summary`).
limit_summary           Each 3-sigma limit of the problem for a candidate record: ``limit``
                        (its label), ``signal``, ``three_sigma``, ``value`` (the limit) and
                        whether it ``holds``.
TunedWeights            The best rho of a tuning run, the plant the run was made on
                        (``params``: the paper's car's parameters or a
                        :class:`ridelab.models.ModelSetup`; ``fingerprint``: its
                        :class:`ridelab.controllers.PlantFingerprint`, derived from ``params``
                        for a run written before it was recorded), the weighted ``outputs``,
                        the ``control_inputs`` and ``disturbances``, the design's
                        ``input_penalty``, the controller period the fitness was evaluated at
                        (``sample_time_s``, None: continuous) and the gamma tolerance its
                        fitness designed with (``rtol``).
table4_summary          The 12 Table 4 indices and forces of a candidate record, their
                        ratios to passive, whether eq (58) holds (all 9 of eq 55 strictly
                        below passive) and the force budget.
FITNESS_INDICES         constant
EVALUATED               constant
FAILED_PENALTY          constant
CHECKPOINT_FILE         constant
COLUMNS                 constant
DEFAULT_GENERATIONS     constant
DEFAULT_POPULATION      constant
DaskExecutor            A Dask distributed cluster: ``scheduler`` address, or a new
                        LocalCluster.
Executor                Interface of the executors: ``map_chunks``, ``map``,
                        ``map_as_completed``, ``describe``; subclass it for another backend.
FITNESS_RTOL            constant
GAConfig                Hyperparameters: ``population`` (even, >= 4), ``generations`` (>=
                        0), ``seed`` (int >= 0), ``crossover_probability`` per pair,
                        ``crossover_eta`` / ``mutation_eta`` (distribution indices),
                        ``mutation_probability`` per variable (None: 1 / n_free).
MissingDependencyError  An optional dependency (e.g.
ProcessExecutor         Local worker processes (fork server or spawn), one BLAS thread each.
ResolvedController      A controller, the plant it acts on and where both came from.
SerialExecutor          Everything in this process.
TuningResult            The result of :func:`run_ga` (the content of ``result.json``): the
                        best member (``best``: rho, fitness, penalised fitness, feasibility,
                        status, gamma_min, bandwidth and, when designed, its Table 4
                        summary), the counts, the history of every generation, the passive
                        RMS, the timing, the executor, the plant ``model``, the
                        configuration (with the parameters) and the software versions.
load_checkpoint         The checkpoint of a run, checked against its own history
                        (:func:`validate_checkpoint`).
load_result             The ``result.json`` of a finished run (a directory or the file
                        itself).
make_executor           ``scheduler`` given: Dask; else ``workers == 1``: serial; else local
                        processes (``workers=None``: all cores).
offspring               Children of the sorted population X (rows in rank order), all draws
                        from ``rng``.
parameter_differences   (field, recorded value, given value) for every field that differs
                        (``source`` is free text and not compared; the road only with
                        ``compare_road``).
read_tuned_weights      The best rho and the recorded parameters of a ``ridelab tune`` run
                        (its result.json).
recorded_parameters     The recorded parameters.
resolve_controller      The controller ``spec`` names (see the module text) and its plant.
run_ga                  Run (or, with ``resume=True`` and a checkpoint in ``out_dir``,
                        continue) the GA.
COST_SIGNALS            constant
run_sweep               The sweep as a tidy :class:`pandas.DataFrame` (columns
                        :data:`COLUMNS`), rows ordered by road class, speed, controller,
                        signal (the order of the arguments).
SweepInterrupted        Ctrl-C (or SIGTERM in the CLI) during :func:`ridelab.tuning.run_sweep`:
                        ``.table`` holds the rows of every scenario finished before it.
THREAD_VARIABLES        The BLAS/OpenMP thread-count variables a worker process is started with.
split_chunks            Split ``items`` into at most ``n_chunks`` contiguous, nearly equal,
                        non-empty lists.
validate_checkpoint     ``data`` if it is a consistent checkpoint, else a :class:`DataError`
                        naming the inconsistency.
worker_blas_threads     The thread count of each BLAS/OpenMP pool this process has loaded, by
                        library file (threadpoolctl): a worker of :class:`ProcessExecutor`
                        reports 1 for each.
worker_environment      The thread variables as a worker sees them (used by the tests).
write_json_atomic       Write ``obj`` as JSON to ``path`` atomically (temp file + fsync +
                        os.replace).
"""

from ._checkpoint import (CHECKPOINT_FILE, load_checkpoint, load_result, validate_checkpoint,
                          write_json_atomic)
from ._executors import (DaskExecutor, Executor, MissingDependencyError, ProcessExecutor,
                         SerialExecutor, make_executor, split_chunks, worker_blas_threads,
                         worker_environment, THREAD_VARIABLES)
from ._ga import DEFAULT_GENERATIONS, DEFAULT_POPULATION, GAConfig, TuningResult, offspring, run_ga
from ._problem import (EVALUATED, FAILED_PENALTY, FITNESS_INDICES, FITNESS_RTOL, FitnessData,
                       SearchBounds, TuningProblem, candidate_summary, evaluate_candidate,
                       limit_summary, load_bounds, table4_summary)
from ._resolve import (ResolvedController, TunedWeights, parameter_differences,
                       read_tuned_weights, recorded_parameters, resolve_controller)
from ._sweep import COLUMNS, COST_SIGNALS, SweepInterrupted, run_sweep

__all__ = ["TuningProblem", "SearchBounds", "FitnessData", "load_bounds", "evaluate_candidate",
           "table4_summary", "FITNESS_INDICES", "EVALUATED", "FAILED_PENALTY", "CHECKPOINT_FILE",
           "COLUMNS", "DEFAULT_GENERATIONS", "DEFAULT_POPULATION", "DaskExecutor", "Executor",
           "FITNESS_RTOL",
           "GAConfig", "MissingDependencyError", "ProcessExecutor", "ResolvedController",
           "SerialExecutor", "TuningResult", "load_checkpoint", "load_result", "make_executor",
           "offspring", "parameter_differences", "read_tuned_weights", "recorded_parameters",
           "resolve_controller", "run_ga", "run_sweep", "SweepInterrupted", "COST_SIGNALS",
           "split_chunks", "validate_checkpoint",
           "worker_blas_threads", "worker_environment", "write_json_atomic", "THREAD_VARIABLES", "candidate_summary",
           "limit_summary", "TunedWeights"]
