"""H-infinity state feedback by the LMI (54) of the seed paper (CVXPY + Clarabel), pure arrays.

    minimise gamma  s.t.  [[A Z + Z A' + B2 W + W' B2', B1,        Z C1' + W' D12'],
                           [B1',                        -gamma I,  0              ],
                           [C1 Z + D12 W,               0,         -gamma I       ]] <= 0,
                          Z >= 0,                                                  (54)

with K = W Z^-1. (54) bounds the L2 gain by gamma itself (bounded real lemma with
P = gamma Z^-1), so its infimum equals the Riccati gamma_min of :mod:`.hinf_riccati`.

Numerics: the raw data span 1e-3 ... 6e4 and Clarabel fails on them, so the LMI is posed on
the scaled data of :func:`.hinf_riccati.scale_hinf_problem` (exact diagonal power-of-2
similarity of states, input scaling, scalar output and disturbance scalings:
gamma_scaled = cz cw gamma), then in Gramian-balanced state coordinates
(:func:`gramian_balancing`, a similarity: gamma unchanged), and gamma is mapped back exactly. The non-strict LMI is solved;
the infimum is approached from inside to the solver's tolerance. Clarabel is the solver; SCS
is used only if asked (``fallback="SCS"``) and the fact is recorded in the result. A status
other than optimal raises :class:`SolverError` with the solver's status.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..errors import SolverError
from .hinf_riccati import _as_arrays, check_state_feedback_structure, scale_hinf_problem


@dataclass
class LmiResult:
    """Optimal gamma of (54) and its certificate, in original units (u = K x)."""

    gamma: float
    K: np.ndarray
    Z: np.ndarray
    W: np.ndarray
    solver: str
    status: str
    solve_time_s: float
    info: dict[str, Any] = field(default_factory=dict)


def gramian_balancing(As, B1s, B2s, C1s) -> np.ndarray | None:
    """Balancing similarity x = Tb x_b (Wc = Wo = Sigma for (A, [B1 B2], C1)), or None if A
    is not Hurwitz or a Gramian is numerically singular beyond repair.

    The diagonal scaling alone leaves the optimal Z spread over ~15 decades (Clarabel then
    stops "optimal" 1-5 % above gamma_min); in balanced coordinates it agrees with the
    Riccati gamma_min to ~1e-6.
    """
    import scipy.linalg as sla

    if not np.linalg.eigvals(As).real.max() < 0:
        return None
    B = np.hstack([B1s, B2s])
    try:
        Wc = sla.solve_continuous_lyapunov(As, -B @ B.T)
        Wo = sla.solve_continuous_lyapunov(As.T, -C1s.T @ C1s)
        try:
            Lc = np.linalg.cholesky(0.5 * (Wc + Wc.T))
        except np.linalg.LinAlgError:   # any invertible factor is a valid similarity
            ec, Vc = np.linalg.eigh(0.5 * (Wc + Wc.T))
            Lc = Vc * np.sqrt(np.maximum(ec, 1e-16 * ec[-1]))[None, :]
        U, s2, _ = np.linalg.svd(Lc.T @ (0.5 * (Wo + Wo.T)) @ Lc)
        if s2[-1] <= 1e-300:
            return None
        Tb = (Lc @ U) / s2[None, :] ** 0.25
    except (np.linalg.LinAlgError, ValueError):
        return None
    return Tb if np.all(np.isfinite(Tb)) and np.linalg.cond(Tb) < 1e12 else None


def _solve(data, solver: str, eps_rel: float):
    import cvxpy as cp

    As, B1s, B2s, C1s, D12s = data
    n, mw, mu, p = As.shape[0], B1s.shape[1], B2s.shape[1], C1s.shape[0]
    Z = cp.Variable((n, n), symmetric=True)
    W = cp.Variable((mu, n))
    g = cp.Variable(nonneg=True)
    top = As @ Z + Z @ As.T + B2s @ W + W.T @ B2s.T
    CZ = C1s @ Z + D12s @ W
    M = cp.bmat([[top, B1s, CZ.T],
                 [B1s.T, -g * np.eye(mw), np.zeros((mw, p))],
                 [CZ, np.zeros((p, mw)), -g * np.eye(p)]])
    cons = [0.5 * (M + M.T) << 0, Z >> 0]
    prob = cp.Problem(cp.Minimize(g), cons)
    kw: dict[str, Any] = {}
    if solver == "CLARABEL":
        kw = dict(tol_gap_abs=eps_rel, tol_gap_rel=eps_rel, tol_feas=eps_rel,
                  max_iter=400)
    elif solver == "SCS":
        kw = dict(eps_abs=eps_rel, eps_rel=eps_rel, max_iters=200000)
    prob.solve(solver=solver, **kw)
    return prob, Z.value, W.value, g.value


def hinf_state_feedback_lmi(A, B1, B2, C1, D12, solver: str = "CLARABEL",
                            fallback: str | None = None, eps_rel: float = 1e-9,
                            check_structure: bool = True, balance: bool = True) -> LmiResult:
    """Minimal gamma of LMI (54) and the LMI gain K = W Z^-1 (original units).

    ``solver``: a CVXPY solver name (default Clarabel). ``fallback``: ``None`` (default: a
    failure raises) or ``"SCS"`` (tried once after a Clarabel failure; recorded in
    ``info["fallback_used"]``). Raises :class:`ModelStructureError` for an unstabilisable
    plant (checked before any solve) and :class:`SolverError` with the solver's status when
    the solve fails or is infeasible. The gain at the optimum is near-degenerate (Z almost
    singular); use :func:`.hinf_riccati.hinf_central_gain` at a margin for a usable design.
    ``balance``: also apply :func:`gramian_balancing` (default; needed for accuracy).
    """
    A, B1, B2, C1, D12 = _as_arrays(A, B1, B2, C1, D12)
    if check_structure:
        check_state_feedback_structure(A, B1, B2, C1, D12)
    data, sc = scale_hinf_problem(A, B1, B2, C1, D12)
    Tb = gramian_balancing(data[0], data[1], data[2], data[3]) if balance else None
    maps = [(np.diag(sc.t), sc.su, sc.cw, sc.cz)]
    if Tb is not None:   # balance, then rescale the balanced data diagonally again
        Tbi = np.linalg.inv(Tb)
        data = (Tbi @ data[0] @ Tb, Tbi @ data[1], Tbi @ data[2], data[3] @ Tb, data[4])
        data, sc2 = scale_hinf_problem(*data)
        maps += [(Tb, np.ones(B2.shape[1]), 1.0, 1.0), (np.diag(sc2.t), sc2.su, sc2.cw, sc2.cz)]
    t0 = time.perf_counter()
    tried = []
    for name in [solver] + ([fallback] if fallback else []):
        try:
            prob, Zs, Ws, gs = _solve(data, name, eps_rel)
            status = str(prob.status)
        except Exception as exc:  # cvxpy.error.SolverError and solver crashes
            status, Zs, Ws, gs = f"error: {type(exc).__name__}: {exc}", None, None, None
        tried.append((name, status))
        if status == "optimal" and Zs is not None and gs is not None:
            break
    else:
        raise SolverError(f"LMI (54) was not solved ({', '.join(f'{n}: {s}' for n, s in tried)})",
                          status=tried[-1][1])
    elapsed = time.perf_counter() - t0
    Z, W, gamma = 0.5 * (Zs + Zs.T), Ws, float(gs)
    for T, su, cw, cz in reversed(maps):
        # data' = (T^-1 A T, cw T^-1 B1, T^-1 B2 Su, cz C1 T, cz D12 Su): the congruence
        # diag(T^-1, cz, cz) maps (54) on data' to (54) on the data with
        # Z = mu T Z' T', W = mu Su W' T', mu = cz / cw, gamma = gamma' / (cz cw)
        mu = cz / cw
        Z, W, gamma = mu * T @ Z @ T.T, mu * su[:, None] * W @ T.T, gamma / (cz * cw)
    Z = 0.5 * (Z + Z.T)
    K = np.linalg.solve(Z.T, W.T).T                          # K = W Z^-1
    info = {"fallback_used": len(tried) > 1, "gramian_balanced": Tb is not None, "attempts": tried, "scaling": sc,
            "gamma_scaled": float(gs), "Z_scaled": Zs, "W_scaled": Ws}
    return LmiResult(gamma, K, Z, W, tried[-1][0], tried[-1][1],
                     elapsed, info)


__all__ = ["hinf_state_feedback_lmi", "LmiResult"]
