"""Designed controllers and plants pickle (a process pool, Dask, a pickle file): rebuilt by
their constructors, read-only again, and the same loop as the original."""

import pickle
from types import MappingProxyType

import numpy as np
import pytest

from ridelab.analysis import stationary_rms
from ridelab.controllers import L2GainDesign, LQGDesign, Passive
from ridelab.paper import PAPER_RHO
from ridelab.tuning import ProcessExecutor


def _same(a, b) -> bool:
    """Equal values, arrays entry by entry, through dicts, lists and tuples."""
    if isinstance(a, dict):
        return isinstance(b, dict) and a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
    if isinstance(a, (list, tuple)):
        return type(a) is type(b) and len(a) == len(b) and all(map(_same, a, b))
    if isinstance(a, np.ndarray):
        return isinstance(b, np.ndarray) and np.array_equal(a, b, equal_nan=True)
    return a == b or (a != a and b != b)          # NaN equals NaN here


@pytest.fixture(scope="module")
def controllers(params, plant):
    return {"passive": Passive(), "l2": L2GainDesign(weights=PAPER_RHO).design(plant),
            "lqg": LQGDesign().design(params)}


@pytest.mark.parametrize("kind", ["passive", "l2", "lqg"])
def test_a_controller_pickles_to_the_same_loop(controllers, plant, kind):
    ctrl = controllers[kind]
    copy = pickle.loads(pickle.dumps(ctrl))
    assert type(copy) is type(ctrl) and copy.name == ctrl.name
    assert _same(dict(copy.info), dict(ctrl.info))
    if kind != "passive":
        # read-only again, as a new instance is
        assert isinstance(copy.info, MappingProxyType)
        arrays = [n for n in ("K", "Ac", "Bc", "Cc", "Dc") if hasattr(ctrl, n)]
        for name in arrays:
            assert np.array_equal(getattr(copy, name), getattr(ctrl, name))
            assert not getattr(copy, name).flags.writeable
    loop, loop_copy = ctrl.closed_loop(plant), copy.closed_loop(plant)
    assert np.array_equal(loop.A, loop_copy.A) and loop.state_names == loop_copy.state_names
    # and the closed loop itself (its meta holds the controller)
    again = pickle.loads(pickle.dumps(loop))
    assert np.array_equal(again.A, loop.A) and dict(again.meta).keys() == loop.meta.keys()
    assert isinstance(again.meta, MappingProxyType)


def _rms_in_worker(controller, plants):
    return [stationary_rms(controller.closed_loop(p), ["head_acc_m_s2"])["head_acc_m_s2"]
            for p in plants]


def test_a_designed_controller_goes_to_a_worker_process(controllers, plant):
    """The L2 gain sent to a worker process with the plant: the RMS it computes there is the
    one computed here (the same arithmetic on the same arrays)."""
    ctrl = controllers["l2"]
    here = stationary_rms(ctrl.closed_loop(plant), ["head_acc_m_s2"])["head_acc_m_s2"]
    with ProcessExecutor(1) as ex:
        (there,), = ex.map_chunks(_rms_in_worker, ctrl, [[plant]])
    assert there == pytest.approx(here, rel=1e-12)
