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
that step; d_k still advances with k.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import ParameterError
from .kalman import FilterEngine, KalmanFilter, _as_float
from .model import EstimationModel

STRUCTURES = ("diagonal", "full")
PATHS = ("fast", "reference")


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
            lam, V = np.linalg.eigh(Rs)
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
    """The Sage-Husa recursion of the module docstring with fewer passes over the (n_seeds,
    n, n) covariance stack (same results to rounding; the tests compare it with the reference
    engine step by step).

    Per step: eq (83) as two stacked matmuls into preallocated buffers; P H^T by one gemm of
    the reshaped stack; S^-1 batched (6 x 6); eq (93) xhat += (P H^T) (S^-1 e); eq (94) as
    P[k|k] = P[k|k-1] - (P H^T) S^-1 (P H^T)^T, which is the expanded Joseph form
    P - L (HP) - (HP)^T L^T + L S L^T with the exact gain L = P H^T S^-1 (the last two terms
    cancel: L S L^T = L (HP)); one matmul and one subtraction instead of four matmuls,
    three subtractions and a symmetrisation. Missing or rejected channels: their gain column
    is zero, as in the reference.
    """

    def __init__(self, *args, **kw):
        super().__init__(*args, **kw)
        s, n, _ = self.P.shape
        p = self.R.shape[1]
        self._buf = np.empty_like(self.P)
        self._left = np.empty((s, n, 2 * p))
        self._right = np.empty((s, 2 * p, n))

    def step(self, z: np.ndarray, u_prev: np.ndarray | None = None) -> np.ndarray:
        m = self.model
        s, p = self.n_seeds, m.n_measurements
        z = np.asarray(z, float).reshape(s, p)
        P = self.P
        n = P.shape[-1]
        if not self.first:
            self.x = self.x @ self.PhiT                                         # eq (89)
            if u_prev is not None and self.GuT.shape[0]:
                self.x += u_prev @ self.GuT
            np.matmul(self.Phi, P, out=self._buf)                               # eq (83)
            np.matmul(self._buf, self.PhiT, out=P)
            P += self.Q
        self.first = False
        zp = self.x @ self.HT
        if u_prev is not None and self.DuT.shape[0]:
            zp = zp + u_prev @ self.DuT
        mask = np.isfinite(z)
        self.missing += ~mask
        e = np.where(mask, z - zp, 0.0)
        e_raw = e
        if self.estimate_mean:
            e = np.where(mask, e - self.r, 0.0)                                 # eq (92)
        PHt = (P.reshape(s * n, n) @ self.HT).reshape(s, n, p)                  # P H^T
        HPH = np.matmul(self.H, PHt)                                            # H P H^T
        if self.gate is not None:
            Sd = np.diagonal(HPH, axis1=1, axis2=2) + np.diagonal(self.R, axis1=1, axis2=2)
            rej = mask & (e * e > self.gate ** 2 * Sd)
            if rej.any():
                self.rejections += rej
                mask = mask & ~rej
                e = np.where(mask, e, 0.0)
        self._adapt(e, HPH, mask, e_raw)                                        # eqs (87)-(88)
        self.last_innovation = e
        if mask.all():
            Sm = HPH + self.R
        else:
            mm = mask[:, :, None] & mask[:, None, :]
            Sm = np.where(mm, HPH + self.R, 0.0) + (~mask)[:, :, None] * self._eye_p
            PHt = PHt * mask[:, None, :]
        LT = np.matmul(np.linalg.inv(Sm), PHt.transpose(0, 2, 1))               # L^T, eq (91)
        self.x += np.matmul(e[:, None, :], LT)[:, 0]                            # eq (93)
        # eq (94), expanded Joseph form P - L(HP) - (HP)^T L^T + L S L^T rewritten for any L
        # as P - U L^T - L (U^T - S L^T) with U = P H^T: one gemm of rank 2p
        left, right = self._left, self._right                                  # (s,n,2p), (s,2p,n)
        left[:, :, :p] = PHt
        left[:, :, p:] = LT.transpose(0, 2, 1)
        right[:, :p] = LT
        np.matmul(Sm, LT, out=right[:, p:])
        np.subtract(PHt.transpose(0, 2, 1), right[:, p:], out=right[:, p:])   # Delta
        np.subtract(P, np.matmul(left, right, out=self._buf), out=self._buf)
        np.add(self._buf, self._buf.transpose(0, 2, 1), out=P)                 # symmetrise
        P *= 0.5
        self.k += 1
        return self.x

    def info(self) -> dict[str, Any]:
        out = super().info()
        out["path"] = "fast"
        return out


@dataclass(frozen=True)
class SageHusaFilter(KalmanFilter):
    """Sage-Husa adaptive Kalman filter (eqs 87-94); see the module docstring.

    ``forgetting`` b in (0, 1) (the paper selects 0.98, Table 5); ``estimate_mean``: estimate
    the measurement-noise mean r (eqs 87, 92); ``structure``: "diagonal" | "full";
    ``floor_ratio``: guard floor of R in units of the assumed R (> 0). ``R`` is the initial /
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
        kw = dict(forgetting=b, estimate_mean=self.estimate_mean, structure=self.structure,
                  floor_ratio=float(self.floor_ratio))
        if self.path == "fast" and self.joseph == "expanded":
            return FastSageHusaEngine(*args, **kw)
        return SageHusaEngine(*args, **kw)


__all__ = ["SageHusaFilter", "SageHusaEngine", "FastSageHusaEngine", "STRUCTURES", "PATHS"]
