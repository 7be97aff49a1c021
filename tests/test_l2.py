"""L2-gain (H-inf) state feedback: LMI == Riccati, the paper's gamma, verification, errors."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from scipy.optimize import minimize_scalar

from ridelab import ModelStructureError, ParameterError, SolverError
from ridelab.controllers import (
    FastPoleWarning,
    L2GainDesign,
    check_state_feedback_structure,
    gain_in_paper_layout,
    hinf_central_gain,
    hinf_gamma_riccati,
    hinf_norm,
    hinf_state_feedback_lmi,
    verify_state_feedback,
)
from ridelab.models import driver_seat_half_car, paper_form
from ridelab.paper import PAPER_GAMMA_MIN, PAPER_RHO

#: LMI vs Riccati gamma_min: both are the same infimum; the LMI's interior-point tolerance
#: (1e-9 gap) and the Riccati bracket (1e-7) leave ~1e-6; the brief asks 1e-4.
GAMMA_RTOL = 1e-4


@pytest.fixture(scope="module")
def problems(plant):
    return {w: L2GainDesign(weights=PAPER_RHO, weighting=w).problem(plant) for w in ("quadratic", "literal")}


@pytest.fixture(scope="module")
def lmi_results(paper_lmi_designs):
    """LMI (54) of the paper's rho, both readings: the answers of the LMI designs' own solves
    (tests/conftest.py), the same problems as ``problems``."""
    return {w: case["lmi"] for w, case in paper_lmi_designs.items()}


@pytest.fixture(scope="module")
def designs(plant, paper_lmi_designs):
    with warnings.catch_warnings():
        warnings.simplefilter("error", FastPoleWarning)
        out = {(w, "riccati"): L2GainDesign(weights=PAPER_RHO, weighting=w,
                                            method="riccati").design(plant)
               for w in ("quadratic", "literal")}
    return out | {(w, "lmi"): case["design"] for w, case in paper_lmi_designs.items()}


@pytest.mark.parametrize("weighting", ["quadratic", "literal"])
def test_lmi_equals_riccati_on_paper_rho(problems, lmi_results, weighting):
    ric = hinf_gamma_riccati(*problems[weighting])
    lmi = lmi_results[weighting]
    assert lmi.status == "optimal" and lmi.solver == "CLARABEL"
    assert not lmi.info["fallback_used"]
    assert ric.gamma_lower < ric.gamma_min <= ric.gamma_lower * (1 + 1e-6)
    assert lmi.gamma == pytest.approx(ric.gamma_min, rel=GAMMA_RTOL)
    # the LMI cannot go below the infimum (beyond its own tolerance)
    assert lmi.gamma >= ric.gamma_lower * (1 - 1e-6)


def test_quadratic_reading_reproduces_paper_gamma(problems):
    """Seed paper, Section 3.2: gamma_min = 13.686 for the printed rho; 5 % tolerance for the
    partly garbled model data. The literal reading is ~50x larger (paper-notes)."""
    quad = hinf_gamma_riccati(*problems["quadratic"]).gamma_min
    lit = hinf_gamma_riccati(*problems["literal"]).gamma_min
    assert quad == pytest.approx(PAPER_GAMMA_MIN, rel=0.05)
    assert 30 < lit / PAPER_GAMMA_MIN < 70


def test_lmi_certificate_verifies(problems, lmi_results):
    for w, res in lmi_results.items():
        out = verify_state_feedback(*problems[w], res.K, res.gamma, Z=res.Z, W=res.W)
        assert out.max_real_pole < 0 and out.z_min_eig_rel > 0
        assert out.hinf_norm <= res.gamma * (1 + 1e-6)


def test_every_design_verifies(designs):
    for (w, m), ctrl in designs.items():
        info = ctrl.info
        assert info["method"] == m and info["weighting"] == w
        assert info["gamma"] == pytest.approx(1.01 * info["gamma_min"], rel=1e-12)
        v = info["verification"]
        assert v["max_real_pole"] < 0
        assert v["hinf_norm"] <= info["gamma"] * (1 + 1e-6)
        # the bound is nearly tight: the central controller is not far from gamma_min
        assert v["hinf_norm"] >= info["gamma_min"] * (1 - 1e-6)
        assert info["sampled_loop_spectral_radius"] < 1
        assert info["fast_poles"] == ()
    a, b = designs[("quadratic", "riccati")], designs[("quadratic", "lmi")]
    assert a.info["gamma_min"] == pytest.approx(b.info["gamma_min"], rel=GAMMA_RTOL)


def _sweep_norm(Acl, B, C):
    """H-inf norm by python-control's frequency response on a dense grid, refined by a
    bounded scalar optimisation around the best grid point (independent of hinf_norm)."""
    import control   # python-control, imported where it is used (costly to import)
    sys = control.ss(Acl, B, C, 0)
    w = np.geomspace(1e-2, 1e4, 6000)
    sv = np.asarray(control.singular_values_response(sys, w).magnitude).reshape(-1)
    k = int(np.argmax(sv))
    f = lambda om: -float(np.asarray(
        control.singular_values_response(sys, [om]).magnitude).reshape(-1)[0])
    res = minimize_scalar(f, bounds=(w[max(k - 1, 0)], w[min(k + 1, w.size - 1)]),
                          method="bounded", options={"xatol": 1e-10})
    return max(sv[k], -res.fun)


def test_closed_loop_norm_matches_python_control(problems, designs):
    A, B1, B2, C1, D12 = problems["quadratic"]
    K = designs[("quadratic", "riccati")].K
    ours = hinf_norm(A + B2 @ K, B1, C1 + D12 @ K)
    ref = _sweep_norm(A + B2 @ K, B1, C1 + D12 @ K)
    assert ref <= ours.norm * (1 + 1e-7)
    assert ours.lower == pytest.approx(ref, rel=1e-6)


def test_hinf_norm_simple_system():
    # G(s) = 1/(s^2 + 2 zeta s + 1): peak 1/(2 zeta sqrt(1 - zeta^2)) (textbook)
    zeta = 0.05
    A = np.array([[0, 1], [-1, -2 * zeta]])
    out = hinf_norm(A, np.array([[0], [1]]), np.array([[1, 0]]))
    assert out.norm == pytest.approx(1 / (2 * zeta * np.sqrt(1 - zeta ** 2)), rel=1e-7)
    assert out.peak_rad_s == pytest.approx(np.sqrt(1 - 2 * zeta ** 2), rel=1e-5)


#: Random weightings compared with the LMI: draws 0-4 of seed 20210, both readings (draw 4
#: quadratic ended "optimal_inaccurate" while Clarabel ran on two threads; on one thread,
#: ridelab's setting, it ends "optimal" under the four kernels CI uses, in 33 iterations).
LMI_CASES = [(i, w) for i in range(5) for w in ("quadratic", "literal")]
#: On these ill-conditioned weightings Clarabel stops above the infimum by up to 1.2e-3
#: relative (measured: draw 1 literal, 8.3e-4 to 1.2e-3 depending on the BLAS kernel; its own
#: gain has a verified norm equal to the LMI value, so that value is a feasible point, not
#: gamma_min). The Riccati bracket [gamma_lower, gamma_min] is checked against the LMI from
#: both sides instead: from below by the LMI's certificate, from above by weak duality, the
#: optimum lying at most tol (1 + ||Z_s||_F + ||W_s||_F) below the scaled value the solver
#: stopped at (absolute gap and relative dual residual tol; see test_lmi_certificate.py).
#: The estimate is exact only up to the norms Clarabel divides its residuals by (its own data
#: and iterate norms in CVXPY's svec variables, off-diagonals scaled by sqrt 2), so a factor 2
#: is allowed on it: measured excess / estimate <= 1.01 over four BLAS kernels (draw 1
#: literal: 1.22e-3 for 1.21e-3 under Haswell, 1.11e-3 for 1.22e-3 under Prescott).
LMI_DUALITY_FACTOR = 2.0


def lmi_duality_bound(lmi) -> float:
    """Relative distance of the LMI value above the infimum that weak duality allows."""
    zs, ws, gs = lmi.info["Z_scaled"], lmi.info["W_scaled"], lmi.info["gamma_scaled"]
    return lmi.info["solver_tol"] * (1 + np.linalg.norm(zs) + np.linalg.norm(ws)) / gs


@pytest.fixture(scope="module")
def random_weightings():
    rng = np.random.default_rng(20210)
    return [10 ** rng.uniform(0, 5, size=9) for _ in range(5)]


@pytest.fixture(scope="module")
def random_lmi(plant, random_weightings):
    out = {}
    for i, w in LMI_CASES:
        data = L2GainDesign(weights=random_weightings[i], weighting=w).problem(plant)
        out[(i, w)] = (data, hinf_state_feedback_lmi(*data, check_structure=False))
    return out


@pytest.fixture(scope="module")
def random_riccati(random_lmi):
    """``random_riccati(case)``: (Riccati design at margin 0.01, its verification, the
    verification of the LMI's gain) of a case of random_lmi, computed on first use and kept
    for the module: the former-failure test reads the same draw (1, literal) as its
    parametrized case, with the same arguments (deterministic: the same objects)."""
    cache = {}

    def get(case):
        if case not in cache:
            data, lmi = random_lmi[case]
            ric = hinf_gamma_riccati(*data, margin=0.01)
            cache[case] = (ric, verify_state_feedback(*data, ric.K, ric.gamma),
                           verify_state_feedback(*data, lmi.K, lmi.gamma, Z=lmi.Z, W=lmi.W))
        return cache[case]
    return get


@pytest.mark.parametrize("case", LMI_CASES, ids=[f"{i}-{w}" for i, w in LMI_CASES])
def test_random_weightings_lmi_vs_riccati(random_lmi, random_riccati, case):
    """Log-uniform rho over 5 decades. Riccati gamma_min is a verified feasible gamma, never
    above the LMI optimum, and the LMI's own gain cannot beat the Riccati lower bound."""
    data, lmi = random_lmi[case]
    ric, v, v_lmi = random_riccati(case)
    assert v.hinf_norm <= ric.gamma * (1 + 1e-6)
    assert ric.gamma_lower < ric.gamma_min <= ric.gamma_lower * (1 + 1e-4)
    assert ric.gamma_min <= lmi.gamma * (1 + 1e-6)
    assert v_lmi.hinf_norm >= ric.gamma_lower * (1 - 1e-6)
    # the Riccati bracket's own width (rtol 1e-7) is added to the duality bound
    assert lmi.gamma <= ric.gamma_min * (1 + LMI_DUALITY_FACTOR * lmi_duality_bound(lmi) + 1e-7)


def test_random_weighting_former_failure(random_lmi, random_riccati):
    """Formerly xfail (draw 1 of seed 20210, literal): a gamma-independent cluster of
    Hamiltonian eigenvalues near 0 (true value 0.00515 (+-1 +-j), computed with error
    ~0.01) spoiled the eigenvalue count, so the iteration returned 16926.7 (2.5x too high)
    and the 1 % back-off failed. Now: the crossing at 69.28 rad/s sets gamma_min."""
    _, lmi = random_lmi[(1, "literal")]
    ric, v, v_lmi = random_riccati((1, "literal"))
    assert ric.gamma_min == pytest.approx(6856.3, rel=1e-4)   # measured, see the docstring
    assert v.hinf_norm <= ric.gamma * (1 + 1e-6)
    # the LMI's own gain: its true norm (6861.998, 69.282 rad/s) lies in [gamma_lower, gamma]
    assert ric.gamma_lower <= v_lmi.hinf_norm <= lmi.gamma * (1 + 1e-6)


def test_hinf_norm_sharp_peak_matches_sweep(random_lmi):
    """The LMI gain of draw 1 (literal) has a closed-loop peak whose Hamiltonian crossings
    carry real parts ~1.6e-6 |lambda|; the strict on-axis test alone returned 6793.69
    (1 % low). Reference: a dense sweep of sigma_max around the peak."""
    from ridelab.controllers import sigma_max
    (A, B1, B2, C1, D12), lmi = random_lmi[(1, "literal")]
    Acl, Ccl = A + B2 @ lmi.K, C1 + D12 @ lmi.K
    ours = hinf_norm(Acl, B1, Ccl)
    D = np.zeros((C1.shape[0], 1))
    ref = max(sigma_max(Acl, B1, Ccl, D, w) for w in np.linspace(69.2, 69.4, 4001))
    assert ours.lower >= ref * (1 - 1e-6)
    assert ours.norm >= ref * (1 - 1e-9)


def test_hinf_norm_of_a_gain_whose_crossings_are_inaccurate_reaches_the_peak(random_lmi):
    """Draw 3 of seed 20210, literal: the LMI's gain is near-degenerate (|K| ~1e10) and the
    Hamiltonian's crossing frequencies are inaccurate (only one, ~75 rad/s, for a peak at
    ~69.3 rad/s); the two-step method alone crept up 1.3e-7 per iteration and stopped with
    max_iter (the LMI's certificate failed). With the local peak search after REFINE_AFTER
    iterations the norm is the peak of a dense sweep (a lower bound: sigma_max values) to
    the method's rtol 1e-8, and certified above it."""
    from ridelab.controllers import sigma_max
    (A, B1, B2, C1, D12), lmi = random_lmi[(3, "literal")]
    Acl, Ccl = A + B2 @ lmi.K, C1 + D12 @ lmi.K
    ours = hinf_norm(Acl, B1, Ccl)
    D = np.zeros((C1.shape[0], 1))
    coarse = np.linspace(1.0, 200.0, 2000)
    w0 = coarse[int(np.argmax([sigma_max(Acl, B1, Ccl, D, w) for w in coarse]))]
    ref = max(sigma_max(Acl, B1, Ccl, D, w) for w in np.linspace(w0 - 0.2, w0 + 0.2, 4001))
    assert ours.norm >= ref * (1 - 1e-9)
    assert ours.lower <= ref * (1 + 1e-9)        # an attained value: never above the peak
    assert ours.norm <= ref * (1 + 3e-8)         # (1 + 2 rtol) lower, lower within the sweep's
    assert ours.norm <= lmi.gamma * (1 + 1e-8)   # the LMI's certificate


def test_the_local_peak_search_changes_no_converging_norm(monkeypatch):
    """Forced from the first iteration, the local peak search gives the same norm (to the
    method's 2 rtol) on a lightly damped two-mode system whose two-step iteration converges."""
    import ridelab.controllers._verify as verify
    A = np.zeros((4, 4))
    A[0, 1] = A[2, 3] = 1.0
    A[1, :2] = [-1.0, -0.02]
    A[3, 2:] = [-9.0, -0.3]
    B = np.array([[0.0], [1.0], [0.0], [1.0]])
    C = np.array([[1.0, 0.0, 1.0, 0.0]])
    plain = hinf_norm(A, B, C)
    monkeypatch.setattr(verify, "REFINE_AFTER", 0)
    refined = hinf_norm(A, B, C)
    assert refined.norm == pytest.approx(plain.norm, rel=2e-8)
    assert refined.peak_rad_s == pytest.approx(plain.peak_rad_s, rel=1e-3)


#: Riccati-only weightings: draws 0-14 of seed 7 in the quadratic reading and draws 0-9 in
#: the literal one. Most take the certified bisection (the fast path's full test fails);
#: its bracket is certified on both sides and measured <= 1.6e-4 wide on these draws
#: (uncertain points near a blow-up of X stop it; 2.2 before the F lower bound, draw 2).
RICCATI_CASES = [(i, "quadratic") for i in range(15)] + [(i, "literal") for i in range(10)]
RICCATI_BRACKET_RTOL = 1e-3


def test_riccati_random_weightings_verify(plant):
    """Many weightings (Riccati only): each central gain passes the independent check, the
    bracket [gamma_lower, gamma_min] is narrow, and below gamma_lower no controller exists."""
    rng = np.random.default_rng(7)
    rhos = [10 ** rng.uniform(0, 5, size=9) for _ in range(15)]
    for i, w in RICCATI_CASES:
        data = L2GainDesign(weights=rhos[i], weighting=w).problem(plant)
        ric = hinf_gamma_riccati(*data, margin=0.01)
        v = verify_state_feedback(*data, ric.K, ric.gamma)
        assert v.hinf_norm <= ric.gamma * (1 + 1e-6), (i, w)
        assert ric.gamma_lower <= ric.gamma_min <= ric.gamma_lower * (1 + RICCATI_BRACKET_RTOL)
        # below gamma_lower no central controller exists
        with pytest.raises(SolverError):
            hinf_central_gain(*data, ric.gamma_lower * (1 - 1e-4))


def test_riccati_lower_bound_at_x_blowup(plant):
    """Formerly strict xfail (draw 15 of seed 7, literal): gamma_min is set by X blowing up
    (hyperbolicity root 380.94); the full test fails spuriously near the blow-up, and the
    bisection on it returned 385.944. Now the bisection runs on certificates (verified gain /
    stabilising indefinite X). Reference infimum 385.788 (measured: the Newton-refined
    stabilising X is indefinite, lambda_min = -2.7 lambda_max, at 385.7838, and a gain with
    verified norm 385.7975 exists; tolerance 1e-4 covers that 4e-5 uncertainty). The LMI
    (Clarabel) stops at 385.923, a feasible point 3.5e-4 above the infimum."""
    rng = np.random.default_rng(7)
    for _ in range(16):
        rho = 10 ** rng.uniform(0, 5, size=9)
    data = L2GainDesign(weights=rho, weighting="literal").problem(plant)
    ric = hinf_gamma_riccati(*data, margin=0.01)
    assert ric.info["method"] == "certified_bisection"
    assert ric.gamma_min == pytest.approx(385.788, rel=1e-4)
    assert 380.94 <= ric.gamma_lower <= ric.gamma_min <= ric.gamma_lower * (1 + 1e-4)
    lmi = hinf_state_feedback_lmi(*data, check_structure=False)
    assert ric.gamma_min <= lmi.gamma * (1 + 1e-6)
    v = verify_state_feedback(*data, ric.K, ric.gamma)
    assert v.hinf_norm <= ric.gamma * (1 + 1e-6)
    # an independent gain at 1e-3 above gamma_min verifies; below gamma_lower none exists
    K, _ = hinf_central_gain(*data, ric.gamma_min * (1 + 1e-3))
    assert verify_state_feedback(*data, K, ric.gamma_min * (1 + 1e-3)).hinf_norm <= \
        ric.gamma_min * (1 + 1e-3) * (1 + 1e-6)
    with pytest.raises(SolverError):
        hinf_central_gain(*data, ric.gamma_lower * (1 - 1e-4))


def test_paper_form_raises_hidden_mode_error(params):
    with pytest.raises(ModelStructureError, match="double zero eigenvalue"):
        L2GainDesign(weights=PAPER_RHO).design(paper_form(params))


def test_unstabilisable_plant_raises():
    # mode at +1 not reachable from u
    A = np.array([[1.0, 0.0], [0.0, -1.0]])
    B1, B2 = np.array([[1.0], [1.0]]), np.array([[0.0], [1.0]])
    C1, D12 = np.array([[1.0, 1.0], [0.0, 0.0]]), np.array([[0.0], [1.0]])
    with pytest.raises(ModelStructureError, match="not stabilisable"):
        check_state_feedback_structure(A, B1, B2, C1, D12)
    with pytest.raises(ModelStructureError):
        hinf_gamma_riccati(A, B1, B2, C1, D12)
    with pytest.raises(ModelStructureError):
        hinf_state_feedback_lmi(A, B1, B2, C1, D12)


def test_rank_deficient_d12_raises_and_regularises():
    A = np.array([[0.0, 1.0], [-1.0, -0.2]])
    B1, B2 = np.array([[0.0], [1.0]]), np.array([[0.0], [1.0]])
    C1, D12 = np.array([[1.0, 0.0]]), np.array([[0.0]])
    with pytest.raises(ModelStructureError, match="full column rank"):
        hinf_gamma_riccati(A, B1, B2, C1, D12)
    from ridelab.controllers import regularise_d12
    C1r, D12r = regularise_d12(C1, D12, 0.1)
    ric = hinf_gamma_riccati(A, B1, B2, C1r, D12r, margin=0.01)
    lmi = hinf_state_feedback_lmi(A, B1, B2, C1r, D12r)
    assert lmi.gamma == pytest.approx(ric.gamma_min, rel=GAMMA_RTOL)


def test_infeasible_gamma_raises_solver_error(problems):
    data = problems["quadratic"]
    with pytest.raises(SolverError) as exc:
        hinf_central_gain(*data, 0.5 * PAPER_GAMMA_MIN)
    assert exc.value.status == "imaginary_axis"


def test_verification_rejects_a_false_bound(problems, designs):
    ctrl = designs[("quadratic", "riccati")]
    with pytest.raises(SolverError, match="exceeds gamma"):
        verify_state_feedback(*problems["quadratic"], ctrl.K, 0.9 * ctrl.info["gamma_min"])
    with pytest.raises(SolverError, match="not Hurwitz"):
        verify_state_feedback(*problems["quadratic"], -ctrl.K * 50, ctrl.info["gamma"])


def test_fast_pole_warning_for_short_sampling_period(plant):
    # at dt = 0.1 s the Nyquist rate is 31 rad/s: the moved poles exceed it
    with pytest.warns(FastPoleWarning, match="Nyquist") as caught:
        ctrl = L2GainDesign(weights=PAPER_RHO, sample_time_s=0.1).design(plant)
    assert ctrl.info["fast_poles"]
    text = str([w for w in caught if issubclass(w.category, FastPoleWarning)][0].message)
    assert "exceed the Nyquist rate" in text and str(complex(
        np.round(ctrl.info["fast_poles"][0], 2))) in text


def test_fast_pole_warning_without_a_pole_above_the_nyquist_rate():
    """A held loop that is unstable at 100 Hz although every pole the controller moved lies
    below pi/dt (the quarter car at a high travel weight): the text says so instead of
    listing no pole as above the Nyquist rate."""
    from ridelab.models import ModelSetup
    plant = ModelSetup.load("quarter_car").plant(delay="pade")
    with pytest.warns(FastPoleWarning) as caught:
        ctrl = L2GainDesign(weights=[1.0, 1e4, 1e5], performance_outputs=[
            "body_acc_m_s2", "sws_m", "dtd_m"], input_penalty=1e-8).design(plant)
    rho = ctrl.info["sampled_loop_spectral_radius"]
    assert ctrl.info["fast_poles"] == () and rho >= 1
    fast = [w for w in caught if issubclass(w.category, FastPoleWarning)]
    assert len(fast) == 1 and str(fast[0].message) == (
        f"L2 design: the sampled-data loop u = K x held over dt = 0.01 s has spectral radius "
        f"{rho:.4g} (>= 1: unstable when implemented at this rate), although no pole it "
        f"moved exceeds the Nyquist rate pi/dt = 314.2 rad/s")


def test_paper_layout_gain(params, designs):
    ctrl = designs[("quadratic", "riccati")]
    KP = gain_in_paper_layout(ctrl, params)
    from ridelab.models import minimal_to_paper
    assert KP.shape == (2, 24)
    np.testing.assert_allclose(KP @ minimal_to_paper(params), ctrl.K, rtol=1e-12,
                               atol=1e-9 * np.abs(ctrl.K).max())


@pytest.mark.parametrize("kwargs, field", [
    ({"weights": [1.0] * 8}, "weights"), ({"weights": [1.0] * 8 + [-1.0]}, "weights"),
    ({"weighting": "squared"}, "weighting"), ({"method": "newton"}, "method"),
    ({"margin": 0.0}, "margin"), ({"sample_time_s": float("nan")}, "sample_time_s"),
])
def test_bad_parameters(kwargs, field):
    with pytest.raises(ParameterError, match=f"'{field}'"):
        L2GainDesign(**{"weights": PAPER_RHO, **kwargs})


def test_weights_are_required():
    """No paper default: a designer without weights names the field."""
    with pytest.raises(ParameterError, match="'weights'.*9 finite numbers > 0"):
        L2GainDesign()


def test_exact_delay_plant_refused(params):
    with pytest.raises(ModelStructureError, match="pade"):
        L2GainDesign(weights=PAPER_RHO).design(driver_seat_half_car(params, rear_delay="exact"))
