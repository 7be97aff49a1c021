"""Sage-Husa adaptive Kalman filter with a forgetting factor (seed paper eqs 87-94).

The paper's eqs (87)-(94) mix k and k+1 and priors and posteriors. The recursion ridelab
implements, per step k = 0, 1, ... (prior xhat[0|-1] = x0, P[0|-1] = P0, R[-1] = the
filter's assumed R, r[-1] = 0)::

    d_k         = (1 - b) / (1 - b^(k+1))           weight (after eq 88); d_0 = 1
    xhat[k|k-1] = Phi xhat[k-1|k-1] + Gamma_u u[k-1]                     eq (89) = (82)
    P[k|k-1]    = Phi P[k-1|k-1] Phi^T + Qd                              eq (83)
    eps[k]      = z[k] - H xhat[k|k-1] - D_u u[k-1] - r[k-1]             eq (92)
    R~[k]       = (1 - d_k) R[k-1] + d_k (eps[k] eps[k]^T - H P[k|k-1] H^T)   eq (88) = (90)
    R[k]        = guard(R~[k])                                           (not in the paper)
    r[k]        = (1 - d_k) r[k-1] + d_k (z[k] - H xhat[k|k-1] - D_u u[k-1])  eq (87)
    L[k]        = P[k|k-1] H^T (H P[k|k-1] H^T + R[k])^-1                eq (91)
    xhat[k|k]   = xhat[k|k-1] + L[k] eps[k]                              eq (93)
    P[k|k]      = Joseph form with R[k]                                  eq (94)

i.e. R is updated with the current innovation and the PRIOR covariance (eq 88 as printed),
and the updated R[k] is used in the current gain (eq 91's R(k+1) next to K(k+1)). With
``estimate_mean=False`` r is held at 0 (eqs 87 and the "- r" of 92 are dropped).

Structure. ``structure="diagonal"`` (default) adapts only the diagonal of R: the paper's
eq (85) writes R = diag(r1..r6) and the sensors are independent; 6 numbers from ~1/(1-b)
innovations are far less noisy than 21. ``structure="full"`` adapts the full matrix (88).

Guard. With d_0 = 1 the first R~ = eps eps^T - H P H^T is a rank-one matrix minus a positive
definite one: never positive definite. Later ones lose definiteness whenever an innovation
is smaller than its predicted spread. The guard keeps R symmetric positive definite: in
channel-scaled coordinates Rs = D^-1 R D^-1 (D = sqrt of the diagonal of the assumed R) each
eigenvalue (diagonal: each entry) is floored at ``floor_ratio``. Each time it acts it is
counted (per channel for the diagonal structure; on every channel for the full one).

Missing, rejected channels: their rows/columns of R and their r entries are not updated at
that step; d_k still advances with k. Every engine rejects, besides the optional
``gate_sigma`` gate, a sample that is +-inf or whose innovation eps_i exceeds
``reject_sigma`` sqrt(S_ii) (default 1e3, S = H P[k|k-1] H^T + R[k-1]) or 1e150 in absolute
value (:mod:`ridelab.estimation.kalman`, REJECT_SIGMA and INNOVATION_MAX): never a genuine
sample, but a 1e200 spike would otherwise make eps eps^T, hence R, overflow to inf and the
filter NaN. A rejected sample gives exactly the update of a missing one. Linear-algebra
failures (a singular or indefinite S, the full structure's eigen-decomposition) raise
:class:`ridelab.errors.SolverError` with a ``status``; the full structure cannot hold an R
whose entries span more than ~1e16 (double precision) and stops with one there.

Engines (``SageHusaFilter.path``), all evaluating this recursion and tested against each
other: "reference" (:class:`SageHusaEngine`, the literal Joseph form), "numpy"
(:class:`FastSageHusaEngine`, a few large BLAS calls per step), "compiled"
(:class:`ridelab.estimation.compiled.CompiledSageHusaEngine`, numba, modal coordinates;
diagonal structure) and "fast", the default: compiled where it can run (numba installed,
diagonal structure, a well-conditioned modal form), else numpy.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.lib.stride_tricks import as_strided
from scipy.linalg.blas import dgemm as _dgemm

from ..errors import ParameterError, SolverError
from .kalman import (FilterEngine, KalmanFilter, _as_float, _linalg, check_innovation_variance,
                     innovation_threshold)
from .model import EstimationModel

STRUCTURES = ("diagonal", "full")
PATHS = ("fast", "compiled", "numpy", "reference")


class SageHusaEngine(FilterEngine):
    adaptive = True

    def __init__(self, *args, forgetting: float, estimate_mean: bool, structure: str,
                 floor_ratio: float, **kw):
        super().__init__(*args, **kw)
        self.b = forgetting
        self.estimate_mean = estimate_mean
        self.structure = structure
        self.floor = floor_ratio
        p = self.R.shape[1]
        self.r = np.zeros((self.n_seeds, p))
        self.scale = np.sqrt(np.diagonal(self.R[0]).copy())         # D of the guard
        self.guard_events = np.zeros(self.n_seeds, dtype=np.int64)
        if structure == "diagonal":
            self.R = self.R * np.eye(p)

    def _mean(self):
        return self.r if self.estimate_mean else None

    def _adapt(self, e, HPH, mask, e_raw):
        b, k = self.b, self.k                                        # b: scalar or (n_seeds,)
        d = (1.0 - b) / (1.0 - b ** (k + 1))                       # d_k (after eq 88)
        if np.ndim(d):
            d = np.asarray(d)[:, None]
        if self.structure == "diagonal":
            Rd = np.diagonal(self.R, axis1=1, axis2=2)
            cand = (1 - d) * Rd + d * (e * e - np.diagonal(HPH, axis1=1, axis2=2))  # eq (88)
            floor = self.floor * self.scale ** 2
            low = cand < floor
            act = mask & low
            self.guard_count += act
            self.guard_events += act.any(axis=1)
            new = np.where(mask, np.maximum(cand, floor), Rd)        # guard
            idx = np.arange(Rd.shape[1])
            self.R[:, idx, idx] = new
        else:
            mm = mask[:, :, None] & mask[:, None, :]
            d3 = d[:, :, None] if np.ndim(d) else d
            cand = (1 - d3) * self.R + d3 * (e[:, :, None] * e[:, None, :] - HPH)    # eq (88)
            cand = np.where(mm, cand, self.R)
            cand = 0.5 * (cand + cand.transpose(0, 2, 1))
            Dinv = 1.0 / self.scale
            Rs = cand * Dinv[None, :, None] * Dinv[None, None, :]
            lam, V = _linalg(np.linalg.eigh, Rs, what="adapted R")
            bad = lam.min(axis=1) < self.floor
            if bad.any():
                lam_c = np.maximum(lam[bad], self.floor)
                Rs_b = np.einsum("sij,sj,skj->sik", V[bad], lam_c, V[bad])
                cand[bad] = Rs_b * self.scale[None, :, None] * self.scale[None, None, :]
                self.guard_count[bad] += 1
                self.guard_events += bad
            self.R = cand
        if self.estimate_mean:                                        # eq (87)
            self.r = np.where(mask, (1 - d) * self.r + d * e_raw, self.r)

    def info(self) -> dict[str, Any]:
        return {"forgetting": self.b, "estimate_mean": self.estimate_mean,
                "structure": self.structure, "floor_ratio": self.floor,
                "guard_events": self.guard_events.copy(), "final_R_diagonal": self.R_diagonal(),
                "final_r": self.r.copy()}


class FastSageHusaEngine(SageHusaEngine):
    """The numpy engine: the Sage-Husa recursion of the module docstring, evaluated with a few
    large BLAS calls per step (same results to rounding; the tests compare it with the reference engine).

    Layout. The covariances and the estimates of all seeds live in one array
    ``B`` (n, n_seeds, n + 1): ``B[:, s, :n] = P_s``, ``B[:, s, n] = xhat_s``. Then

    * eqs (83) + (89) for all seeds are two gemms, ``Phi @ B`` as (n) x (n) @ (n) x (S (n+1))
      and ``(.) @ blockdiag(Phi^T, 1)`` as (n S) x (n+1) @ (n+1) x (n+1) with Qd accumulated
      by the gemm (beta = 1): [Phi P Phi^T + Qd, Phi xhat];
    * ``H @ B`` is one gemm giving [H P_s, H xhat_s] (U^T and the predicted measurement),
      and H P H^T one more; every gemm is issued in blocks of at most GEMM_BLOCK_MNK so that
      OpenBLAS runs it on the calling thread (robust on a shared machine, see there);
    * S_s^-1 (6 x 6, eq 91) for all seeds at once by a symmetric sweep (Gauss-Jordan for
      symmetric positive definite matrices) vectorised over the seeds (no per-matrix LAPACK
      call; S is positive definite, no pivoting is needed);
    * eqs (93) and (94) are one batched rank-2p product per seed,
      [U, L/2] [L^T/2, 0; U^T, -2 eps] = [(U L^T + L U^T)/2, -L eps], subtracted from B.

    Eq (94). With the exact gain L = U S^-1 (U = P H^T) the Joseph form of the reference
    engine, P - L U^T - U L^T + L S L^T, equals P - U S^-1 U^T; it is evaluated here in the
    symmetric arrangement P - (U L^T + L U^T)/2 (symmetric up to the order of the terms, so
    no separate symmetrisation pass). Measured against the reference engine (Joseph form,
    symmetrised every step): 2e-12 relative on the estimates over 10,000 steps x 100 seeds
    (``python -m benchmarks estimation``); the tests check 1e-9 with NaN samples, the gate,
    the full structure and the mean estimate.

    Missing or rejected channels: their rows and columns of S are replaced by the identity
    and their rows of U^T by 0 (zero gain column), as in the reference engine.
    ``P`` and ``x`` are properties: reading gives a copy (n_seeds, n, n) / (n_seeds, n),
    assigning writes into ``B``.
    """

    def __init__(self, *args, **kw):
        super().__init__(*args, **kw)
        n, p, S = self.model.n_states, self.model.n_measurements, self.n_seeds
        m = n + 1
        self._n, self._p = n, p
        B = np.zeros((n, S, m))
        B[:, :, :n] = self._pending.pop("P").transpose(1, 0, 2)
        B[:, :, n] = self._pending.pop("x").T
        self.B = B                                         # never rebound: views below
        C = self._C = np.empty_like(B)
        PhiTe = np.zeros((m, m))                           # blockdiag(Phi^T, 1)
        PhiTe[:n, :n] = self.PhiT
        PhiTe[n, n] = 1.0
        self._PhiTe = PhiTe
        self._Phie_F = np.asfortranarray(PhiTe.T)          # blockdiag(Phi, 1), Fortran order
        self._HTe = np.zeros((m, p))
        self._HTe[:n] = self.HT
        self._Qe = np.zeros((n, 1, m))
        self._Qe[:, 0, :n] = self.Q
        R3 = self._R3 = np.zeros((3 * p, S, m))            # [U^T; L^T/2; U^T], see above
        HPH = self._HPH = np.empty((p, S, p))              # [a, s, b] = (H P_s H^T)[a, b]
        M = self._M = np.empty((p, p, S))                  # S_s, then -S_s^-1
        self._tmp = np.empty((p, p, S))
        self._row = np.empty((p, S))
        self._piv = np.empty((p, S))                     # 1 / pivot of each sweep step
        self._Si2 = np.empty((S, p, p))
        self._t1 = np.empty((S, p))
        it = B.itemsize
        self._Mdiag = as_strided(M, shape=(p, S), strides=((p + 1) * S * it, it))
        self._hdiag = as_strided(HPH, shape=(S, p), strides=(p * it, (S * p + 1) * it))
        self._R_seen = None
        self._floor2 = self.floor * self.scale ** 2
        self._gemm_beta = _gemm_beta_works()
        # gemm blocks small enough for OpenBLAS to run each on one thread (GEMM_BLOCK_MNK);
        # all views are made once (a numpy view costs ~0.3 us, ~40 of them per step)
        B2, C2 = B.reshape(n, -1), C.reshape(n, -1)
        self._v_phi = [(B2[:, c], C2[:, c]) for c in _blocks(S * m, n * n)]
        B2, C2 = B.reshape(n * S, -1), C.reshape(n * S, -1)
        rows = _blocks(n * S, m * m)
        self._v_phit = ([(C2[r].T, B2[r].T) for r in rows] if self._gemm_beta
                        else [(C2[r], B2[r]) for r in rows])
        UT = R3[:p]
        B2, U2 = B.reshape(n, -1), UT.reshape(p, -1)
        self._v_h = [(B2[:, c], U2[:, c]) for c in _blocks(S * m, p * n)]
        U2, H2 = UT.reshape(p * S, -1), HPH.reshape(p * S, p)
        self._v_hh = [(U2[r], H2[r]) for r in _blocks(p * S, m * p)]
        self._UT = UT
        self._zp = UT[:, :, n].T                           # H xhat[k|k-1], (S, p)
        self._HPH_S = HPH.transpose(1, 0, 2)               # (S, p, p)
        self._HPH_M = HPH.transpose(0, 2, 1)               # (p, p, S)
        self._UTs = UT[:, :, :n].transpose(1, 0, 2)        # U_s^T, (S, p, n)
        self._LT2 = R3[p:2 * p, :, :n].transpose(1, 0, 2)  # L_s^T / 2, (S, p, n)
        self._U3, self._e3 = R3[2 * p:], R3[2 * p:, :, n]
        self._left = R3[:2 * p, :, :n].transpose(1, 2, 0)  # [U, L/2], (S, n, 2p)
        self._right = R3[p:].transpose(1, 0, 2)            # [L^T/2, 0; U^T, -2 e], (S, 2p, n+1)
        self._Ct = C.transpose(1, 0, 2)
        self._MS = M.transpose(2, 0, 1)
        self._sw = [(M[k, k], M[k], M[k][:, None, :], M[:, k], self._piv[k]) for k in range(p)]

    # -- P and x live in B -------------------------------------------------------------------
    def _get(self, name):
        if "B" not in self.__dict__:
            return self._pending[name]
        n = self._n
        if name == "P":
            return np.ascontiguousarray(self.B[:, :, :n].transpose(1, 0, 2))
        return np.ascontiguousarray(self.B[:, :, n].T)

    def _set(self, name, value):
        if "B" not in self.__dict__:
            self.__dict__.setdefault("_pending", {})[name] = np.asarray(value, float)
            return
        n = self._n
        value = np.asarray(value, float)
        if name == "P":
            self.B[:, :, :n] = np.broadcast_to(value, (self.n_seeds, n, n)).transpose(1, 0, 2)
        else:
            self.B[:, :, n] = np.broadcast_to(value, (self.n_seeds, n)).T

    P = property(lambda self: self._get("P"), lambda self, v: self._set("P", v))
    x = property(lambda self: self._get("x"), lambda self, v: self._set("x", v))

    def _Rdiag(self):
        """Writable (S, p) view of the diagonal of R (remade if R was rebound)."""
        if self.R is not self._R_seen:
            p = self._p
            self._R_seen = self.R
            self._Rd = as_strided(self.R, shape=(self.n_seeds, p),
                                  strides=(p * p * self.R.itemsize, (p + 1) * self.R.itemsize))
        return self._Rd

    # -- one step ------------------------------------------------------------------------------
    def step(self, z: np.ndarray, u_prev: np.ndarray | None = None) -> np.ndarray:
        S, n, p = self.n_seeds, self._n, self._p
        z = np.asarray(z, float).reshape(S, p)
        B = self.B
        matmul = np.matmul
        if not self.first:
            # eqs (83), (89): [Phi P Phi^T + Qd, Phi xhat] for all seeds
            Phi = self.Phi
            for b, c in self._v_phi:
                matmul(Phi, b, out=c)
            if self._gemm_beta:
                np.copyto(B, self._Qe)
                Phie = self._Phie_F
                for c, b in self._v_phit:
                    _dgemm(1.0, Phie, c, beta=1.0, c=b, overwrite_c=1)
            else:
                for c, b in self._v_phit:
                    matmul(c, self._PhiTe, out=b)
                B += self._Qe
            if u_prev is not None and self.GuT.shape[0]:
                B[:, :, n] += (u_prev @ self.GuT).T
        self.first = False
        H = self.H
        for b, u in self._v_h:
            matmul(H, b, out=u)                                 # [H P_s, H xhat_s]
        HTe = self._HTe
        for u, h in self._v_hh:
            matmul(u, HTe, out=h)                               # H P_s H^T
        zp = self._zp
        if u_prev is not None and self.DuT.shape[0]:
            zp = zp + u_prev @ self.DuT
        e = e_raw = z - zp                      # NaN where missing, +-inf where infinite
        if self.estimate_mean:
            e = e - self.r                                      # eq (92)
        Sd = self._hdiag + self._Rdiag()                        # diagonal of S
        # missing (NaN), infinite and absurd samples (kalman.REJECT_SIGMA): False here
        mask = np.abs(e) <= innovation_threshold(Sd, self.reject_sigma)
        full = bool(mask.all())
        if not full:
            check_innovation_variance(Sd, "adaptive filter")
            nan = np.isnan(z)
            self.missing += nan
            self.rejections += ~(mask | nan)
            e = np.where(mask, e, 0.0)
            e_raw = np.where(mask, e_raw, 0.0)
        if self.gate is not None:
            rej = mask & (e * e > self.gate ** 2 * Sd)
            if rej.any():
                self.rejections += rej
                mask = mask & ~rej
                full = False
                e = np.where(mask, e, 0.0)
        diagonal = self.structure == "diagonal"
        if full and diagonal:
            self._adapt_diagonal(e, e_raw)                      # eqs (87)-(88)
        else:
            self._adapt(e, self._HPH_S, mask, e_raw)
        self.last_innovation = e
        M = self._M                                             # S = H P H^T + R
        if diagonal:
            np.copyto(M, self._HPH_M)
            self._Mdiag += self._Rdiag().T
        else:
            np.add(self._HPH_M, self.R.transpose(1, 2, 0), out=M)
        if not full:
            mT = mask.T
            M[...] = np.where(mT[:, None, :] & mT[None, :, :], M, 0.0)
            self._Mdiag[...] = np.where(mT, self._Mdiag, 1.0)
            self._UT *= mT[:, :, None]
        self._sweep()                                           # M = -S^-1
        np.multiply(self._MS, -0.5, out=self._Si2)              # S^-1 / 2
        matmul(self._Si2, self._UTs, out=self._LT2)             # L^T / 2 (eq 91), last column 0
        np.copyto(self._U3, self._UT)
        np.multiply(e.T, -2.0, out=self._e3)
        # eqs (93)-(94): B -= [U, L/2] [L^T/2, 0; U^T, -2 eps]
        matmul(self._left, self._right, out=self._Ct)
        B -= self._C
        self.k += 1
        return np.ascontiguousarray(B[:, :, n].T)

    def _sweep(self):
        """M (p, p, S) <- -M^-1 by the symmetric sweep over all pivots, vectorised over S.

        SolverError unless every pivot is positive and finite (for a symmetric M: unless M is
        positive definite)."""
        tmp, r = self._tmp, self._row
        M = self._M
        multiply, copyto = np.multiply, np.copyto
        for Mkk, Mk, Mk3, Mck, d in self._sw:
            np.divide(1.0, Mkk, out=d)
            multiply(Mk, d, out=r)
            multiply(Mk3, r, out=tmp)
            M -= tmp
            copyto(Mk, r)
            copyto(Mck, r)
            np.negative(d, out=Mkk)
        piv = self._piv
        if not (piv.min() > 0.0 and piv.max() < np.inf):
            raise SolverError("the innovation covariance of the adaptive filter is not positive"
                              " definite", status="not_positive_definite")

    def _adapt_diagonal(self, e, e_raw):
        """Eqs (87)-(88) and the guard, diagonal structure, no missing channel (the same
        operations as :meth:`SageHusaEngine._adapt`, in place)."""
        b, k = self.b, self.k
        d = (1.0 - b) / (1.0 - b ** (k + 1))                   # d_k (after eq 88)
        if not isinstance(d, float):
            d = np.asarray(d)[:, None]
        Rd, t1 = self._Rdiag(), self._t1
        np.multiply(e, e, out=t1)
        t1 -= self._hdiag
        t1 *= d
        Rd *= 1 - d
        Rd += t1                                               # eq (88)
        low = Rd < self._floor2
        if low.any():                                          # guard
            self.guard_count += low
            self.guard_events += low.any(axis=1)
            np.maximum(Rd, self._floor2, out=Rd)
        if self.estimate_mean:                                 # eq (87)
            self.r = (1 - d) * self.r + d * e_raw

    def info(self) -> dict[str, Any]:
        out = super().info()
        out["path"] = "numpy"
        return out


#: largest m n k of one gemm call: OpenBLAS runs a gemm with m n k <= 65536 x 4 (its default
#: GEMM_MULTITHREAD_THRESHOLD) on one thread. A threaded gemm of this size gains little and
#: on a loaded machine waits for a descheduled thread: measured with two busy processes on
#: two cores, Phi @ B for 100 seeds took 3-35 ms as one threaded call, 50 us as 5 blocks.
GEMM_BLOCK_MNK = 65536 * 4


def _blocks(total: int, mnk_per_unit: int) -> list[slice]:
    """Split range(total) into equal slices of at most GEMM_BLOCK_MNK / mnk_per_unit."""
    size = max(1, GEMM_BLOCK_MNK // mnk_per_unit)
    nb = -(-total // size)
    size = -(-total // nb)
    return [slice(i, min(i + size, total)) for i in range(0, total, size)]


def _gemm_beta_works() -> bool:
    """True if scipy's dgemm updates c = B.T in place (overwrite_c on a Fortran view)."""
    a = np.asfortranarray(np.eye(2))
    b = np.arange(6.0).reshape(3, 2)
    c = np.ones((3, 2))
    out = _dgemm(1.0, a, b.T, beta=1.0, c=c.T, overwrite_c=1)
    return np.shares_memory(out, c) and np.array_equal(c, b + 1.0)


@dataclass(frozen=True)
class SageHusaFilter(KalmanFilter):
    """Sage-Husa adaptive Kalman filter (eqs 87-94); see the module docstring.

    ``forgetting`` b in (0, 1) (the paper selects 0.98, Table 5); ``estimate_mean``: estimate
    the measurement-noise mean r (eqs 87, 92); ``structure``: "diagonal" | "full";
    ``floor_ratio``: guard floor of R in units of the assumed R (> 0); ``path``: the engine,
    one of PATHS (module docstring; "compiled" raises ParameterError where it cannot run,
    "fast" falls back to "numpy"). ``R`` is the initial /
    assumed R (weight 1 - d_0 = 0 with the paper's d_k: it is used only by the gate at k = 0).
    Other fields as :class:`KalmanFilter`.
    """

    forgetting: float = 0.98
    estimate_mean: bool = False
    structure: str = "diagonal"
    floor_ratio: float = 0.01
    name: str = "akf"
    path: str = "fast"

    def __post_init__(self):
        super().__post_init__()
        b = self.forgetting
        if isinstance(b, bool) or not isinstance(b, (int, float)) or not 0 < b < 1:
            raise ParameterError("SageHusaFilter", "forgetting", "a number b with 0 < b < 1", b)
        if not isinstance(self.estimate_mean, bool):
            raise ParameterError("SageHusaFilter", "estimate_mean", "True or False",
                                 self.estimate_mean)
        if self.structure not in STRUCTURES:
            raise ParameterError("SageHusaFilter", "structure", f"one of {STRUCTURES}",
                                 self.structure)
        _as_float("SageHusaFilter", "floor_ratio", self.floor_ratio)
        if self.path not in PATHS:
            raise ParameterError("SageHusaFilter", "path", f"one of {PATHS}", self.path)

    def start(self, model: EstimationModel, n_seeds: int,
              forgetting_per_seed: np.ndarray | None = None) -> SageHusaEngine:
        """Engine for n_seeds rows; ``forgetting_per_seed`` (n_seeds,) overrides b per row
        (used by the forgetting-factor search to batch all b values together)."""
        b = float(self.forgetting)
        if forgetting_per_seed is not None:
            b = np.asarray(forgetting_per_seed, float).reshape(n_seeds)
            if not np.all((b > 0) & (b < 1)):
                raise ParameterError("SageHusaFilter.start", "forgetting_per_seed",
                                     "numbers b with 0 < b < 1", b)
        args = (model, n_seeds, self._R0(model), self.x0, self.P0, self.gate_sigma,
                self.joseph, None, False)
        kw = dict(reject_sigma=float(self.reject_sigma), forgetting=b,
                  estimate_mean=self.estimate_mean, structure=self.structure,
                  floor_ratio=float(self.floor_ratio))
        if self.path == "reference" or self.joseph != "expanded":
            if self.path == "compiled":
                raise ParameterError("SageHusaFilter", "path", "'compiled' with joseph="
                                     "'expanded'", f"path='compiled', joseph={self.joseph!r}")
            return SageHusaEngine(*args, **kw)
        if self.path in ("fast", "compiled"):
            from .compiled import CompiledSageHusaEngine, modal_form, numba_available
            why = None
            if not numba_available():
                why = "numba is not installed (pip install \"ridelab[fast]\")"
            elif self.structure != "diagonal":
                why = "the compiled engine runs structure='diagonal' only"
            else:
                modal = modal_form(model.Phi)
                if modal is None:
                    why = "Phi has no well-conditioned modal form"
            if why is None:
                return CompiledSageHusaEngine(*args, modal=modal, **kw)
            if self.path == "compiled":
                raise ParameterError("SageHusaFilter", "path", f"'compiled' where it can run"
                                     f" ({why})", "compiled")
        return FastSageHusaEngine(*args, **kw)


__all__ = ["SageHusaFilter", "SageHusaEngine", "FastSageHusaEngine", "STRUCTURES", "PATHS"]
