"""Hook to the tuning issue's genetic algorithm (``ridelab.tuning``) for Table 4's fourth column.

``--quick`` never runs the GA: the fourth column is the L2 design at the paper's rho.
The full run calls ``ridelab.tuning`` when it offers a GA run; the protocol this hook uses
(:func:`tuned_design`) is written down here so the two sides stay in step.
"""

from __future__ import annotations

import importlib
import importlib.util

from ...controllers.l2 import PAPER_RHO, L2GainDesign

#: Seed and size of the GA run of the full report (budget: the whole report <= 3 min).
GA_SEED = 2021
GA_GENERATIONS = 20
GA_POPULATION = 40


def _tuning_module():
    if importlib.util.find_spec("ridelab.tuning") is None:
        return None
    try:
        return importlib.import_module("ridelab.tuning")
    except ImportError:
        return None


def tuned_design(ctx):
    """(controller, label, info) for the fourth column, or None if the GA is not available.

    ``info`` may hold ``history`` (a mapping with ``generation``, ``best`` and optionally
    ``mean`` sequences) for the convergence figure, and ``rho``.
    """
    if ctx.quick:
        ctrl = L2GainDesign(weights=PAPER_RHO, weighting="quadratic").design(ctx.plant)
        return (ctrl, "quick run: the L2 design at the paper's rho (the GA is not run with "
                      "--quick; the full run tunes rho with the GA)",
                {"rho": list(PAPER_RHO), "history": None, "ga_run": False})
    tuning = _tuning_module()
    if tuning is None:
        return None
    runner = getattr(tuning, "run_for_report", None)
    if runner is None:
        return None
    result = runner(ctx.params, seed=GA_SEED, generations=GA_GENERATIONS,
                    population=GA_POPULATION)
    rho = list(getattr(result, "rho", getattr(result, "best_rho", [])))
    ctrl = getattr(result, "controller", None)
    if ctrl is None:
        ctrl = L2GainDesign(weights=rho, weighting="quadratic").design(ctx.plant)
    history = getattr(result, "history", None)
    return (ctrl, f"GA-tuned rho = {[float(f'{r:.4g}') for r in rho]} (seed {GA_SEED}, "
                  f"{GA_GENERATIONS} generations x {GA_POPULATION})",
            {"rho": rho, "history": history, "ga_run": True})
