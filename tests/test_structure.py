"""Structure tests: ranks, hidden modes of the paper form, tolerance robustness."""

import numpy as np
import pytest

from ridelab.analysis.structure import DEFAULT_TOL, structure, structure_report
from ridelab.models import NamedStateSpace, paper_form


@pytest.fixture(scope="module")
def report(params):
    return structure_report(params)


def test_minimal_form_ranks(report):
    r = report["minimal"]
    # the actuators cannot move the 4 road/Padé states; one of the two identical road-filter
    # modes at -2*pi*f0 is unreachable from a single noise; all 22 are seen by the sensors
    assert (r.ctrb_u, r.ctrb_w, r.obsv, r.hidden_modes) == (18, 21, 22, 0)


def test_paper_form_hidden_modes_detected_and_named(report):
    r = report["paper_form"]
    assert (r.ctrb_u, r.ctrb_w, r.obsv, r.hidden_modes) == (18, 21, 22, 2)
    assert all(abs(z) < 1e-6 for z in r.hidden_eigenvalues)
    assert "x10" in r.explanation and "double zero eigenvalue" in r.explanation
    assert "rank(S) = 24" in r.explanation


def test_hidden_mode_shape_is_the_seat_mount_violation(params):
    """The right null space of A_P^2 (the Jordan pair at 0) is the driver and seat mount
    moving together (x3..x7, x10) with the rest of the vehicle at rest, in position and
    velocity."""
    A = paper_form(params).A
    U, s, Vh = np.linalg.svd(A @ A)
    X = Vh[-2:].T
    expected = np.zeros((24, 2))
    for i in (3, 4, 5, 6, 7, 10):
        expected[9 + i, 0] = 1.0          # positions x_i
        expected[i - 1, 1] = 1.0          # velocities x_i'
    # the two subspaces coincide: principal angles ~ 0
    Q, _ = np.linalg.qr(expected)
    cosines = np.linalg.svd(Q.T @ X, compute_uv=False)
    assert cosines.min() > 1 - 1e-8


@pytest.mark.parametrize("tol", [1e-14, 1e-13, 1e-12, 1e-11])
def test_counts_are_robust_to_the_tolerance(params, tol):
    rep = structure_report(params, tol=tol)
    assert rep["minimal"].to_dict()["hidden_modes"] == 0
    assert (rep["paper_form"].ctrb_w, rep["paper_form"].obsv,
            rep["paper_form"].hidden_modes) == (21, 22, 2)
    assert rep["minimal"].ctrb_u == 18


def test_detects_a_plain_uncontrollable_and_unobservable_mode():
    """A diagonal toy system with one mode decoupled from everything."""
    A = np.diag([-1.0, -2.0, -3.0])
    B = np.array([[1.0, 0, 1], [1.0, 0, 1], [0.0, 0, 0]])   # u1, u2 (zero), w
    C = np.array([[1.0, 1.0, 0.0]] * 6) * np.arange(1, 7)[:, None]
    names_y = ["body_acc_front_m_s2", "sws_front_m", "dtd_front_m", "body_acc_rear_m_s2",
               "sws_rear_m", "dtd_rear_m"]
    sys = NamedStateSpace(A, B, C, np.zeros((6, 3)), ["a", "b", "c"],
                          ["force_front_n", "force_rear_n", "road_noise"], names_y)
    r = structure(sys, tol=DEFAULT_TOL)
    assert (r.ctrb_u, r.ctrb_w, r.obsv, r.hidden_modes) == (2, 2, 2, 1)
    assert r.hidden_eigenvalues[0] == pytest.approx(-3.0)


def test_structure_json_shape(report):
    d = report["paper_form"].to_dict()
    for key in ("ctrb_u", "ctrb_w", "obsv", "hidden_modes"):
        assert isinstance(d[key], int)
    assert d["tol"] == DEFAULT_TOL
