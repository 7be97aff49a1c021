"""A solver's status is recorded, never trusted: the LMI (54) and the covariance SDP accept
"optimal" and "optimal_inaccurate" answers only through an independent certificate, and raise
SolverError (with the solver's status) when the certificate fails or there is no answer."""

from __future__ import annotations

import numpy as np
import pytest

from ridelab.controllers import (
    LMI_SOLVER_TOL,
    SDP_CERT_RTOL,
    L2GainDesign,
    OptimalDesign,
    hinf_gamma_riccati,
    hinf_state_feedback_lmi,
    scaled_problem,
    verify_by_sdp,
)
from ridelab.controllers import _hinf_lmi as hinf_lmi
from ridelab.controllers import _optimal as optimal
from ridelab.errors import SolverError
from ridelab.paper import PAPER_RHO

REAL_LMI_SOLVE = hinf_lmi._solve
REAL_SDP_SOLVE = optimal._solve_covariance_sdp


@pytest.fixture(scope="module")
def data(plant):
    """(A, B1, B2, C1, D12) of the paper's L2 problem (quadratic reading of eq 55)."""
    return L2GainDesign(weights=PAPER_RHO).problem(plant)


@pytest.fixture(scope="module")
def riccati(data):
    return hinf_gamma_riccati(*data)


@pytest.fixture(scope="module")
def solved(paper_lmi_designs):
    """``hinf_state_feedback_lmi`` of ``data`` and the raw Clarabel answer it was given:
    dict(result=, scaled=, answer=), as the LMI design of the paper's rho (quadratic reading,
    the problem ``data``) solved it once for the run (tests/conftest.py). The tests that
    relabel or edit an answer at the default tolerance start from this one instead of
    solving the same problem again (``_relabel`` checks that it is this problem)."""
    case = paper_lmi_designs["quadratic"]
    return dict(result=case["lmi"], scaled=case["scaled"], answer=case["answer"])


@pytest.fixture(scope="module")
def lmi(solved):
    return solved["result"]


def _relabel(status, edit=None, eps_rel=None, solved=None):
    """A stand-in for the LMI solve: Clarabel's answer, optionally edited, reported with
    ``status``. The answer is ``solved``'s (the recorded solve of this very problem, checked
    array by array) or, at another tolerance ``eps_rel``, a new solve."""
    def solve(d, solver, tol):
        if eps_rel is None:
            for given, recorded in zip(d, solved["scaled"], strict=True):
                assert np.array_equal(given, recorded)      # the recorded problem
            _, Z, W, g, stats = solved["answer"]
            Z, W = Z.copy(), W.copy()
        else:
            _, Z, W, g, stats = REAL_LMI_SOLVE(d, solver, eps_rel)
        if edit is not None:
            Z, W, g = edit(Z, W, g)
        return status, Z, W, g, stats
    return solve


# -- LMI (54) -------------------------------------------------------------------------------
def test_lmi_records_status_and_certificate(lmi):
    assert lmi.info["solver_status"] == lmi.status == "optimal"
    assert lmi.info["accepted_by"] == "lmi54_residual+hinf_norm"
    cert = lmi.info["certificate"]
    assert cert["lmi_max_eig_scaled"] <= LMI_SOLVER_TOL
    assert cert["max_real_pole"] < 0
    # the certificate's own bound: the independent H-inf norm does not exceed gamma(1 + tol)
    assert cert["hinf_norm"] <= lmi.gamma * (1 + LMI_SOLVER_TOL)


def test_inaccurate_answer_that_verifies_is_accepted(data, solved, monkeypatch):
    # the true answer with the status Clarabel gives on some BLAS kernels
    monkeypatch.setattr(hinf_lmi, "_solve", _relabel("optimal_inaccurate", solved=solved))
    res = hinf_state_feedback_lmi(*data, check_structure=False)
    assert res.status == res.info["solver_status"] == "optimal_inaccurate"
    assert res.info["accepted_by"] == "lmi54_residual+hinf_norm"
    # the point of the "optimal" solve, accepted as it was: the status changes nothing
    lmi = solved["result"]
    assert res.gamma == lmi.gamma
    np.testing.assert_array_equal(res.K, lmi.K)


def test_loose_clarabel_answer_is_certified_as_an_achieved_bound(data, riccati, monkeypatch):
    """Clarabel stopped at 1e-4: a genuinely inexact interior point, reported inaccurate.
    It is accepted because the certificate (at the full tolerance sqrt(eps)) holds: its
    gamma is an achieved L2 gain, so it is above the Riccati lower bound (up to the
    certificate's tolerance) and above the infimum by about the loose tolerance."""
    loose = 1e-4
    monkeypatch.setattr(hinf_lmi, "_solve", _relabel("optimal_inaccurate", eps_rel=loose))
    res = hinf_state_feedback_lmi(*data, check_structure=False)
    assert res.info["solver_status"] == "optimal_inaccurate"
    cert = res.info["certificate"]
    assert cert["hinf_norm"] <= res.gamma * (1 + LMI_SOLVER_TOL)
    assert res.gamma >= riccati.gamma_lower / (1 + LMI_SOLVER_TOL)
    # a stop at absolute gap 1e-4 on gamma_scaled (~0.013) leaves gamma at most
    # loose / gamma_scaled above the optimum, plus the dual-residual term (see below)
    zs, ws, gs = res.info["Z_scaled"], res.info["W_scaled"], res.info["gamma_scaled"]
    bound = loose * (1 + np.linalg.norm(zs) + np.linalg.norm(ws)) / gs
    assert res.gamma <= riccati.gamma_min * (1 + bound)


def _shift_z(Z, W, g):
    """Z with its smallest eigenvalue moved to minus itself (indefinite)."""
    lam = np.linalg.eigvalsh(0.5 * (Z + Z.T))[0]
    return Z - 2 * lam * np.eye(Z.shape[0]), W, g


#: Perturbed answers and the check that must refuse each one:
#: gamma 0.1 % low -> the closed loop's H-inf norm exceeds it by 1e-3, five decades above
#: the certificate's tolerance sqrt(eps); Z made indefinite -> the Z > 0 test; W doubled ->
#: adds B2 W + W' B2' (a term of the residual's scale) to the tight block, so the LMI's largest
#: eigenvalue is a sizeable fraction of the scale, >> sqrt(eps).
PERTURBED = [(lambda Z, W, g: (Z, W, g * (1 - 1e-3)), "exceeds gamma"),
             (_shift_z, "not positive definite"),
             (lambda Z, W, g: (Z, 2 * W, g), r"LMI \(54\) is violated")]


@pytest.mark.parametrize("edit, match", PERTURBED, ids=["gamma_low", "z_indefinite", "w_doubled"])
def test_inaccurate_answer_that_does_not_verify_is_rejected(data, solved, monkeypatch, edit,
                                                            match):
    monkeypatch.setattr(hinf_lmi, "_solve", _relabel("optimal_inaccurate", edit, solved=solved))
    with pytest.raises(SolverError, match=match) as exc:
        hinf_state_feedback_lmi(*data, check_structure=False)
    assert exc.value.status == "optimal_inaccurate"


def test_optimal_status_does_not_bypass_the_certificate(data, solved, monkeypatch):
    monkeypatch.setattr(hinf_lmi, "_solve", _relabel(
        "optimal", lambda Z, W, g: (Z, W, g * (1 - 1e-3)), solved=solved))
    with pytest.raises(SolverError, match="certificate failed") as exc:
        hinf_state_feedback_lmi(*data, check_structure=False)
    assert exc.value.status == "optimal"


def test_infeasible_still_raises(data, monkeypatch):
    monkeypatch.setattr(hinf_lmi, "_solve",
                        lambda d, solver, tol: ("infeasible", None, None, None, {}))
    with pytest.raises(SolverError) as exc:
        hinf_state_feedback_lmi(*data, check_structure=False)
    assert exc.value.status == "infeasible"


def test_unstabilisable_plant_without_the_structure_check_raises():
    # mode at +1 not reachable from u: no (Z, W, gamma) satisfies (54); whatever Clarabel
    # says, no answer can pass the certificate
    A = np.array([[1.0, 0.0], [0.0, -1.0]])
    B1, B2 = np.array([[1.0], [1.0]]), np.array([[0.0], [1.0]])
    C1, D12 = np.array([[1.0, 1.0], [0.0, 0.0]]), np.array([[0.0], [1.0]])
    with pytest.raises(SolverError) as exc:
        hinf_state_feedback_lmi(A, B1, B2, C1, D12, check_structure=False)
    assert exc.value.status != "optimal"


def test_lmi_gamma_equals_riccati_gamma_min(lmi, riccati):
    """Both are the infimum of (54). Lower side: the certificate proves gamma (1 + tol) >=
    ||T_K||_inf >= gamma_inf >= gamma_lower (certified Riccati bound). Upper side: Clarabel
    stops with absolute gap tol on gamma_scaled and dual residual tol relative; by weak
    duality the optimum is above gamma_scaled - tol (1 + ||Z_s||_F + ||W_s||_F), so gamma is
    above the infimum by at most that over gamma_scaled; the Riccati bracket adds its 1e-7."""
    tol = lmi.info["solver_tol"]
    assert tol == LMI_SOLVER_TOL
    assert lmi.gamma >= riccati.gamma_lower / (1 + tol)
    zs, ws, gs = lmi.info["Z_scaled"], lmi.info["W_scaled"], lmi.info["gamma_scaled"]
    bound = tol * (1 + np.linalg.norm(zs) + np.linalg.norm(ws)) / gs + 1e-7
    assert lmi.gamma <= riccati.gamma_min * (1 + bound)


# -- covariance SDP of the optimal designer -------------------------------------------------
@pytest.fixture(scope="module")
def sdp_case(plant, optimal_driver_case):
    """Scaled problem (driver RMS subject to vehicle <= passive and the paper's forces), its
    certified dual bound and one real Clarabel answer (status, P, Y, tau, time): the answer
    the designer's own solve got (recorded once per run: tests/conftest.py)."""
    obj, cons, _ = OptimalDesign("driver", "passive",
                                 "vehicle<=passive,force<=265.79,390.68")._resolve(plant)
    sp = scaled_problem(plant, obj, cons)
    recorded = optimal_driver_case["scaled"]
    # the recorded answer is the SDP of this very problem
    for field in ("A", "B1", "B2", "Co", "Do", "Cc", "Dc", "t"):
        assert np.array_equal(getattr(sp, field), getattr(recorded, field)), field
    assert sp.su == recorded.su
    # the certified dual bound of this problem: solve_minimax of these very arrays, as the
    # designer computed it (``bound`` of OptimalDesign.solve, recorded in its info) rather
    # than a second identical solve_minimax (deterministic on equal input)
    bound = optimal_driver_case["result"].info["dual_bound_ratio"]
    return sp, bound, optimal_driver_case["answer"]


def _sdp_answer(case, status, edit=None):
    _, P, Y, tau, dt = case
    if edit is not None:
        P, Y, tau = edit(P, Y, tau)
    return lambda sp, solver, tol: (status, P, Y, tau, dt)


def test_sdp_inaccurate_answer_that_verifies_is_accepted(sdp_case, monkeypatch):
    sp, bound, case = sdp_case
    monkeypatch.setattr(optimal, "_solve_covariance_sdp", _sdp_answer(case, "optimal_inaccurate"))
    v = verify_by_sdp(sp, lower_bound=bound)
    assert v["status"] == "optimal_inaccurate"
    assert v["accepted_by"] == "lyapunov_gain+dual_bound"
    # what the certificate guarantees, restated: the Lyapunov-evaluated gain meets the
    # bounds and the claimed value within SDP_CERT_RTOL, and the value is not below the bound
    assert v["gain_constraint_ratio_max"] <= 1 + SDP_CERT_RTOL
    assert v["gain_primal_ratio"] <= v["ratio"] * (1 + SDP_CERT_RTOL)
    assert v["ratio"] >= bound * (1 - SDP_CERT_RTOL)


def test_sdp_answer_below_the_dual_bound_is_rejected(sdp_case, monkeypatch):
    # tau 1 % low: sqrt(tau) is 0.5 % below the certified bound and below what its gain
    # reaches, five times the certificate's tolerance
    sp, bound, case = sdp_case
    monkeypatch.setattr(optimal, "_solve_covariance_sdp", _sdp_answer(
        case, "optimal_inaccurate", lambda P, Y, t: (P, Y, 0.99 * t)))
    with pytest.raises(SolverError, match="certificate") as exc:
        verify_by_sdp(sp, lower_bound=bound)
    assert exc.value.status == "optimal_inaccurate"


def test_sdp_answer_whose_gain_breaks_the_claim_is_rejected(sdp_case, monkeypatch):
    # Y = 0 is the passive gain: worst driver ratio 1, not the claimed ~0.43
    sp, bound, case = sdp_case
    monkeypatch.setattr(optimal, "_solve_covariance_sdp", _sdp_answer(
        case, "optimal_inaccurate", lambda P, Y, t: (P, 0 * Y, t)))
    with pytest.raises(SolverError, match="not the claimed") as exc:
        verify_by_sdp(sp)
    assert exc.value.status == "optimal_inaccurate"


def test_sdp_answer_with_an_indefinite_p_is_rejected(sdp_case, monkeypatch):
    sp, bound, case = sdp_case
    monkeypatch.setattr(optimal, "_solve_covariance_sdp", _sdp_answer(
        case, "optimal", lambda P, Y, t: (-P, Y, t)))
    with pytest.raises(SolverError, match="not positive definite") as exc:
        verify_by_sdp(sp)
    assert exc.value.status == "optimal"


def test_sdp_infeasible_still_raises(sdp_case, monkeypatch):
    sp, bound, _ = sdp_case
    monkeypatch.setattr(optimal, "_solve_covariance_sdp",
                        lambda sp, solver, tol: ("infeasible", None, None, None, 0.0))
    with pytest.raises(SolverError) as exc:
        verify_by_sdp(sp, lower_bound=bound)
    assert exc.value.status == "infeasible"
