"""Controllability, observability and hidden modes, computed so they can be trusted.

Naive Krylov ranks are meaningless on this model (the controllability matrix has condition
numbers around 1e21), and even an orthogonal staircase loses the hidden modes of the paper
form in rounding. ridelab uses a modal (PBH) test instead:

1. balance: a diagonal similarity (``scipy.linalg.matrix_balance``) brings rows and columns
   of A to comparable norms; input columns and output rows are scaled to unit norm (neither
   changes a rank or a mode);
2. cluster the eigenvalues (within ``1e-5 * ||A||``: a Jordan block of size k is split by
   rounding into k eigenvalues about eps^(1/k) * ||A|| apart) and, for each cluster of size k
   around lambda, take orthonormal bases Y (left) and X (right) of the null spaces of
   (A - lambda I)^k: the cluster's generalised eigenspaces;
3. the number of modes of the cluster reached by B is the rank of
   Y^H [B, N B, ..., N^(k-1) B] / ||B|| (N = (A - lambda I)/||A||), the number seen by C the
   rank of [C; C N; ...] X / ||C||, with singular values below ``tol`` counted as zero. For a
   simple eigenvalue this is the PBH test: the cosine between the left eigenvector and B.
4. ctrb/obsv are n minus the modes missed; a *hidden* mode is missed by every input and every
   output (k - reached - seen, at least 0, per cluster).

Default ``tol = 1e-13``. On the seed vehicle the weakest genuine coupling is the road noise to
the fastest seat/driver mode (cosine 1.7e-11 in the paper form, 1.5e-10 in the minimal form),
and the largest structural zero is 2.5e-15 (the actuators on the paper form's hidden Jordan
block): the tolerance sits two decades from each (tests/test_structure.py checks that the
counts hold from 1e-14 to 1e-11).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Sequence

import numpy as np
import scipy.linalg as sla

from ..models import signals as S
from ..models.statespace import NamedStateSpace

DEFAULT_TOL = 1e-13


def balance(A: np.ndarray, B: np.ndarray, C: np.ndarray):
    """Diagonal similarity T so that T^-1 A T is balanced; B, C transformed and their columns
    (rows) normalised. Returns (Ab, Bb, Cb, t) with t the diagonal of T."""
    Ab, (t, _perm) = sla.matrix_balance(A, permute=False, separate=True)
    Bb = B / t[:, None]
    Cb = C * t[None, :]
    bn = np.linalg.norm(Bb, axis=0)
    cn = np.linalg.norm(Cb, axis=1)
    Bb = Bb / np.where(bn > 0, bn, 1.0)          # zero columns (rows) stay zero
    Cb = Cb / np.where(cn > 0, cn, 1.0)[:, None]
    return Ab, Bb, Cb, t


def _clusters(lam: np.ndarray, radius: float) -> list[list[int]]:
    groups, used = [], np.zeros(lam.size, bool)
    for i in np.argsort(lam.real):
        if used[i]:
            continue
        g = [j for j in range(lam.size) if not used[j] and abs(lam[j] - lam[i]) <= radius]
        used[g] = True
        groups.append(g)
    return groups


def _rank(M: np.ndarray, tol: float) -> tuple[int, float]:
    if M.size == 0:
        return 0, 0.0
    s = np.linalg.svd(M, compute_uv=False)
    return int((s > tol).sum()), float(s.max())


def modal_tests(A: np.ndarray, B: np.ndarray, C: np.ndarray, tol: float = DEFAULT_TOL):
    """Per eigenvalue cluster of a balanced (A, B, C): (lambda, k, n_reached, n_seen,
    coupling_B, coupling_C). Columns of B and rows of C should be normalised."""
    n = A.shape[0]
    nA = np.linalg.norm(A, 2)
    nB = np.linalg.norm(B, 2) if B.size else 1.0
    nC = np.linalg.norm(C, 2) if C.size else 1.0
    lam = np.linalg.eigvals(A)
    out = []
    for g in _clusters(lam, 1e-5 * nA):
        k = len(g)
        lc = lam[g].mean()
        N = (A - lc * np.eye(n)) / nA
        U, _, Vh = np.linalg.svd(np.linalg.matrix_power(N, k))
        Y, X = U[:, -k:], Vh.conj().T[:, -k:]
        kb = np.hstack([np.linalg.matrix_power(N, j) @ B for j in range(k)]) / nB
        kc = np.vstack([C @ np.linalg.matrix_power(N, j) for j in range(k)]) / nC
        rb, cb = _rank(Y.conj().T @ kb, tol)
        rc, cc = _rank(kc @ X, tol)
        out.append((complex(lc), k, min(rb, k), min(rc, k), cb, cc))
    return out


@dataclass(frozen=True)
class ModeInfo:
    """One eigenvalue cluster: whether all its modes are reached by u, by w, seen by y, and
    the largest coupling singular value of each test (the PBH cosine for a simple mode)."""

    eigenvalue: complex
    controllable_u: bool
    controllable_w: bool
    observable: bool
    coupling_u: float
    coupling_w: float
    coupling_y: float


@dataclass(frozen=True)
class StructureReport:
    """Ranks and modes of one model form."""

    form: str
    n_states: int
    ctrb_u: int
    ctrb_w: int
    ctrb_uw: int
    obsv: int
    hidden_modes: int
    tol: float
    modes: tuple[ModeInfo, ...] = field(repr=False)
    hidden_eigenvalues: tuple[complex, ...] = ()
    explanation: str = ""

    def to_dict(self) -> dict:
        return {"form": self.form, "n_states": self.n_states, "ctrb_u": self.ctrb_u,
                "ctrb_w": self.ctrb_w, "ctrb_uw": self.ctrb_uw, "obsv": self.obsv,
                "hidden_modes": self.hidden_modes, "tol": self.tol,
                "hidden_eigenvalues": [[z.real, z.imag] for z in self.hidden_eigenvalues],
                "uncontrollable_from_u": [[m.eigenvalue.real, m.eigenvalue.imag]
                                          for m in self.modes if not m.controllable_u],
                "uncontrollable_from_w": [[m.eigenvalue.real, m.eigenvalue.imag]
                                          for m in self.modes if not m.controllable_w],
                "unobservable": [[m.eigenvalue.real, m.eigenvalue.imag]
                                 for m in self.modes if not m.observable],
                "explanation": self.explanation}


def structure(system: NamedStateSpace, measurements: Sequence[str] = S.MEASUREMENTS,
              control_inputs: Sequence[str] = S.CONTROL_INPUTS, noise_input: str = S.ROAD_NOISE,
              tol: float = DEFAULT_TOL, form: str | None = None) -> StructureReport:
    """Controllability from u and from the road noise, observability from the measurements,
    and the hidden modes (missed by every input and every output)."""
    iu = system.index("input", list(control_inputs))
    iw = [system.index("input", noise_input)]
    iy = system.index("output", list(measurements))
    A = system.A
    Ab, Bb, Cb, t = balance(A, system.B[:, iu + iw], system.C[iy])
    _, _, Call, _ = balance(A, system.B, system.C)
    Bu, Bw, Ball = Bb[:, :len(iu)], Bb[:, len(iu):], Bb
    n = A.shape[0]
    res_u = modal_tests(Ab, Bu, Cb, tol)
    res_w = modal_tests(Ab, Bw, Cb, tol)
    res_all = modal_tests(Ab, Ball, Call, tol)
    modes, hidden, hidden_eigs = [], 0, []
    miss_u = miss_w = miss_uw = miss_y = 0
    for (lam, k, ru, ry, cu, cy), (_, _, rw, _, cw, _), (_, _, ra, rya, _, _) in zip(
            res_u, res_w, res_all):
        miss_u += k - ru
        miss_w += k - rw
        miss_uw += k - ra
        miss_y += k - ry
        h = max(0, k - ra - rya)
        hidden += h
        hidden_eigs += [lam] * h
        modes.append(ModeInfo(lam, ru == k, rw == k, ry == k, cu, cw, cy))
    form = form or str(system.meta.get("coordinates", "model"))
    text = _explain(form, n, hidden, hidden_eigs)
    return StructureReport(form, n, n - miss_u, n - miss_w, n - miss_uw, n - miss_y, hidden,
                           tol, tuple(modes), tuple(hidden_eigs), text)


def _explain(form: str, n: int, hidden: int, eigs) -> str:
    if hidden == 0:
        return (f"The {form} model ({n} states) has no hidden mode: every mode is reached by the "
                f"actuators or the road, or seen by the six measurements.")
    ev = ", ".join(f"{z.real:.2g}{z.imag:+.2g}j" for z in eigs) or "near 0"
    return (f"The {form} model ({n} states) carries {hidden} hidden mode(s) (eigenvalues {ev}): "
            "the seat-mount displacement x10 is kept as a state although eq (12) fixes it, "
            "x10 = x - c*theta = ((b+c) x8 + (a-c) x9)/(a+b). The violation "
            "e = x10 - ((b+c) x8 + (a-c) x9)/(a+b) obeys e'' = 0 for every force and road input "
            "(eqs 18-20: alpha5 = ((b+c) alpha1 + (a-c) alpha4)/(a+b), and likewise for alpha6, "
            "alpha3), so (e, e') is a double zero eigenvalue with a Jordan block that no input "
            "moves and no output sees. No feedback can move it, so the paper's rank(S) = 24 and "
            "rank(M) = 24 cannot hold, its Lyapunov equation is singular, the strict LMI (54) is "
            "infeasible for every gamma, and a Kalman filter's covariance grows without bound "
            "along it. ridelab works in the minimal 22-state coordinates and maps to this layout "
            "on request.")


def structure_report(params, tol: float = DEFAULT_TOL) -> dict[str, StructureReport]:
    """Both forms of the paper's vehicle: ``{"minimal": ..., "paper_form": ...}``."""
    from ..models.paper_form import paper_form
    from ..models.vehicle import driver_seat_half_car
    return {"minimal": structure(driver_seat_half_car(params, rear_delay="pade"), tol=tol,
                                 form="minimal"),
            "paper_form": structure(paper_form(params), tol=tol, form="paper_form")}
