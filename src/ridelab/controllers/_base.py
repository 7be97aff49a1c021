"""Controller types and the closed loop.

A designer (e.g. ``L2GainDesign(...)``) holds hyperparameters; ``design(plant)`` returns one of
these immutable controllers, whose ``closed_loop(plant)`` gives a :class:`NamedStateSpace`
with the remaining (noise) inputs and the plant's outputs, ready for
:func:`ridelab.analysis.stationary_rms` or for simulation.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any, Mapping, Sequence

import numpy as np

from .._validation import frozen_array as _frozen
from .._validation import frozen_reduce
from .._validation import positive
from ..errors import ModelStructureError, ParameterError
from ..models import NamedStateSpace, zoh_matrices
from ..models import signals as S


def _tagged(sys: NamedStateSpace, controller: str) -> NamedStateSpace:
    """The same system with ``meta["controller"]`` set."""
    meta = dict(sys.meta)
    meta["controller"] = controller
    return NamedStateSpace(sys.A, sys.B, sys.C, sys.D, sys.state_names, sys.input_names,
                           sys.output_names, meta)


class Controller:
    """Interface: ``closed_loop(plant) -> NamedStateSpace``; ``name``; ``info``."""

    name: str = "controller"
    info: Mapping[str, Any] = MappingProxyType({})

    def closed_loop(self, plant: NamedStateSpace) -> NamedStateSpace:  # pragma: no cover
        raise NotImplementedError

    #: pickled through the constructor, ``info`` as a plain dict (:func:`frozen_reduce`)
    __reduce_ex__ = frozen_reduce


@dataclass(frozen=True, eq=False)
class Passive(Controller):
    """No actuator force (u = 0): the passive suspension."""

    name: str = "passive"
    info: Mapping[str, Any] = field(default_factory=dict)

    def closed_loop(self, plant: NamedStateSpace) -> NamedStateSpace:
        controls = set(S.CONTROL_INPUTS) | set(plant.meta.get("control_inputs", ()))
        noise = [n for n in plant.input_names if n not in controls]
        return _tagged(plant.select(inputs=noise), self.name)


#: Sign conventions of a state-feedback gain: ridelab's u = +K x, and MATLAB's and
#: python-control's ``lqr`` convention u = -K x.
GAIN_CONVENTIONS = ("u=+Kx", "u=-Kx")


@dataclass(frozen=True, eq=False)
class StateFeedback(Controller):
    """u = K x on the named plant states (static full-state feedback)."""

    K: np.ndarray
    state_names: tuple[str, ...]
    control_inputs: tuple[str, ...] = S.CONTROL_INPUTS
    name: str = "state_feedback"
    info: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self):
        object.__setattr__(self, "K", _frozen(self.K))
        object.__setattr__(self, "state_names", tuple(self.state_names))
        object.__setattr__(self, "control_inputs", tuple(self.control_inputs))
        object.__setattr__(self, "info", MappingProxyType(dict(self.info)))
        shape = (len(self.control_inputs), len(self.state_names))
        if self.K.shape != shape:
            raise ParameterError(self.name, "K", f"an array of shape {shape} (control inputs x "
                                 "state names)", f"shape {self.K.shape}")
        if not np.all(np.isfinite(self.K)):
            raise ParameterError(self.name, "K", "finite entries", "non-finite entries")

    @classmethod
    def from_gain(cls, K, state_names: Sequence[str], *, sign: str,
                  control_inputs: Sequence[str] = S.CONTROL_INPUTS,
                  plant: NamedStateSpace | None = None, name: str = "state_feedback",
                  info: Mapping[str, Any] | None = None) -> "StateFeedback":
        """A state feedback from a gain computed elsewhere (MATLAB, python-control, a paper).

        ``sign`` is required: ``"u=-Kx"`` is MATLAB's and python-control's ``lqr`` convention
        (u = -K x), ``"u=+Kx"`` ridelab's; the stored gain is always ridelab's (u = +K x).
        ``state_names`` name K's columns, ``control_inputs`` its rows. With ``plant``, the
        columns are mapped by name onto the plant's states: the plant's states K does not
        name get zero gain (listed in ``info["zero_gain_states"]``), and names the plant does
        not have are an error that lists exactly them.
        """
        owner = "StateFeedback.from_gain"
        if sign not in GAIN_CONVENTIONS:
            raise ParameterError(owner, "sign", f"one of {GAIN_CONVENTIONS} (the convention "
                                 "of the gain as given)", sign)
        K = np.array(K, dtype=float, ndmin=2)
        names, inputs = [str(s) for s in state_names], [str(u) for u in control_inputs]
        if K.shape != (len(inputs), len(names)):
            raise ParameterError(owner, "K", f"an array of shape {(len(inputs), len(names))} "
                                 "(control inputs x state names)", f"shape {K.shape}")
        if len(set(names)) != len(names):
            raise ParameterError(owner, "state_names", "distinct names", names)
        K = -K if sign == "u=-Kx" else K
        out_info = {"source_gain_convention": sign, "gain_convention": "u=+Kx"}
        if plant is not None:
            unknown = [s for s in names if s not in plant.state_names]
            if unknown:
                raise ParameterError(owner, "state_names", "states of the plant (the plant "
                                     f"has {len(plant.state_names)}: see plant.state_names)",
                                     f"{unknown}, which the plant does not have")
            missing_inputs = [u for u in inputs if u not in plant.input_names]
            if missing_inputs:
                raise ParameterError(owner, "control_inputs", "inputs of the plant",
                                     f"{missing_inputs}, which the plant does not have")
            full = np.zeros((len(inputs), plant.n_states))
            for j, s in enumerate(names):
                full[:, plant.state_names.index(s)] = K[:, j]
            out_info["zero_gain_states"] = [s for s in plant.state_names if s not in names]
            K, names = full, list(plant.state_names)
        out_info.update(info or {})
        return cls(K, names, inputs, name=name, info=out_info)

    def closed_loop(self, plant: NamedStateSpace) -> NamedStateSpace:
        if tuple(plant.state_names) != self.state_names:
            raise ModelStructureError(
                f"controller '{self.name}' was designed for states {list(self.state_names)}, "
                f"the plant has {list(plant.state_names)}")
        return _tagged(plant.with_feedback(self.K, self.control_inputs), self.name)


@dataclass(frozen=True, eq=False)
class OutputFeedback(Controller):
    """Dynamic controller from named plant outputs y (e.g. the 6 measurements of eq 74):

    xc' = Ac xc + Bc y,   u = Cc xc + Dc y.

    The closed loop's state is [plant states, controller states]. Measurement-noise inputs
    are not added here (see the estimation module); the loop sees the true measurements.
    """

    Ac: np.ndarray
    Bc: np.ndarray
    Cc: np.ndarray
    Dc: np.ndarray
    measurement_names: tuple[str, ...]
    controller_state_names: tuple[str, ...]
    control_inputs: tuple[str, ...] = S.CONTROL_INPUTS
    name: str = "output_feedback"
    info: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self):
        for name in ("Ac", "Bc", "Cc", "Dc"):
            object.__setattr__(self, name, _frozen(getattr(self, name)))
        for name in ("measurement_names", "controller_state_names", "control_inputs"):
            object.__setattr__(self, name, tuple(getattr(self, name)))
        object.__setattr__(self, "info", MappingProxyType(dict(self.info)))
        nc, ny, nu = (len(self.controller_state_names), len(self.measurement_names),
                      len(self.control_inputs))
        for name, shape in (("Ac", (nc, nc)), ("Bc", (nc, ny)), ("Cc", (nu, nc)),
                            ("Dc", (nu, ny))):
            if getattr(self, name).shape != shape:
                raise ParameterError(self.name, name, f"an array of shape {shape}",
                                     f"shape {getattr(self, name).shape}")

    def closed_loop(self, plant: NamedStateSpace) -> NamedStateSpace:
        cu = plant.index("input", self.control_inputs)
        rest = [i for i in range(plant.n_inputs) if i not in cu]
        iy = plant.index("output", self.measurement_names)
        Cy, Dyu, Dyw = plant.C[iy], plant.D[np.ix_(iy, cu)], plant.D[np.ix_(iy, rest)]
        Bu, Bw = plant.B[:, cu], plant.B[:, rest]
        # u = Cc xc + Dc (Cy x + Dyu u + Dyw w)  ->  u = E (Dc Cy x + Cc xc + Dc Dyw w)
        E = np.linalg.inv(np.eye(len(cu)) - self.Dc @ Dyu)
        Ux, Uc, Uw = E @ self.Dc @ Cy, E @ self.Cc, E @ self.Dc @ Dyw
        # y = Cy x + Dyu u + Dyw w
        Yx, Yc, Yw = Cy + Dyu @ Ux, Dyu @ Uc, Dyw + Dyu @ Uw
        A = np.block([[plant.A + Bu @ Ux, Bu @ Uc],
                      [self.Bc @ Yx, self.Ac + self.Bc @ Yc]])
        B = np.vstack([Bw + Bu @ Uw, self.Bc @ Yw])
        Du = plant.D[:, cu]
        C = np.hstack([plant.C + Du @ Ux, Du @ Uc])
        D = plant.D[:, rest] + Du @ Uw
        meta = dict(plant.meta)
        meta["controller"] = self.name
        meta["closed_loop_inputs"] = self.control_inputs
        # what a loop with limits needs to feed the changed forces to the controller's states
        meta["output_feedback"] = {"Bc": self.Bc.tolist(), "Dc": self.Dc.tolist(),
                                   "measurements": list(self.measurement_names),
                                   "controller_states": list(self.controller_state_names)}
        return NamedStateSpace(A, B, C, D,
                               list(plant.state_names) + list(self.controller_state_names),
                               [plant.input_names[i] for i in rest], plant.output_names, meta)

    def discretize(self, sample_time_s: float) -> "DiscreteOutputFeedback":
        """Zero-order-hold equivalent at ``sample_time_s`` [s]: the measurements held over each
        period drive xc' = Ac xc + Bc m exactly (eq 77 applied to the controller:
        Ac_d = e^{Ac T}, Bc_d = int_0^T e^{Ac s} ds Bc), u = Cc xc + Dc m."""
        T = positive(f"{self.name}.discretize", "sample_time_s", sample_time_s)
        Ad, Bd = zoh_matrices(self.Ac, self.Bc, T)
        info = dict(self.info)
        info.update(discretization="zoh", continuous_controller=self.name)
        return DiscreteOutputFeedback(Ad, Bd, self.Cc, self.Dc, self.measurement_names,
                                      self.controller_state_names, float(T),
                                      self.control_inputs, name=self.name, info=info)


@dataclass(frozen=True, eq=False)
class DiscreteOutputFeedback(Controller):
    """Discrete controller at period ``sample_time_s`` [s] from named plant outputs m:

    xc[k+1] = Ac xc[k] + Bc m[k],   u[k] = Cc xc[k] + Dc m[k],

    m[k] sampled at t_k (before the force is updated), u[k] held over [t_k, t_k + T). It has
    no continuous-time closed loop: its figures come from
    :func:`ridelab.analysis.evaluate_sampled`.
    """

    Ac: np.ndarray
    Bc: np.ndarray
    Cc: np.ndarray
    Dc: np.ndarray
    measurement_names: tuple[str, ...]
    controller_state_names: tuple[str, ...]
    sample_time_s: float
    control_inputs: tuple[str, ...] = S.CONTROL_INPUTS
    name: str = "discrete_output_feedback"
    info: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self):
        OutputFeedback.__post_init__(self)
        object.__setattr__(self, "sample_time_s",
                           positive(self.name, "sample_time_s", self.sample_time_s))

    def closed_loop(self, plant: NamedStateSpace) -> NamedStateSpace:
        raise ModelStructureError(
            f"controller '{self.name}' is discrete (period {self.sample_time_s:g} s) and has no "
            f"continuous-time closed loop: evaluate it with ridelab.analysis.evaluate_sampled")


@dataclass(frozen=True, eq=False)
class DelayedStateFeedback(Controller):
    """Discrete state feedback at period ``sample_time_s`` [s] with one period of computation
    delay: the force computed from the samples at t_k is applied over [t_{k+1}, t_{k+2})::

        v[k] = K x[k] + K_held u[k],   u[k+1] = v[k],

    u[k] the force held over the current period (computed one period before, known to the
    controller). The state of the delay-augmented zero-order-hold model is [x[k]; u[k]]
    (G. F. Franklin, J. D. Powell & M. L. Workman, *Digital Control of Dynamic Systems*, 3rd
    ed., 1998, sec. 4.3.4; K. J. Astrom & B. Wittenmark, *Computer-Controlled Systems*, 3rd
    ed., 1997, sec. 2.3). No continuous-time closed loop: its figures come from
    :func:`ridelab.analysis.evaluate_sampled`, which runs it with its delay."""

    K: np.ndarray
    K_held: np.ndarray
    state_names: tuple[str, ...]
    sample_time_s: float
    control_inputs: tuple[str, ...] = S.CONTROL_INPUTS
    name: str = "delayed_state_feedback"
    info: Mapping[str, Any] = field(default_factory=dict)

    #: The force is applied one period after the samples it is computed from.
    computation_delay = True

    def __post_init__(self):
        for name in ("K", "K_held"):
            object.__setattr__(self, name, _frozen(getattr(self, name)))
        object.__setattr__(self, "state_names", tuple(self.state_names))
        object.__setattr__(self, "control_inputs", tuple(self.control_inputs))
        object.__setattr__(self, "info", MappingProxyType(dict(self.info)))
        object.__setattr__(self, "sample_time_s",
                           positive(self.name, "sample_time_s", self.sample_time_s))
        m = len(self.control_inputs)
        for name, shape in (("K", (m, len(self.state_names))), ("K_held", (m, m))):
            M = getattr(self, name)
            if M.shape != shape:
                raise ParameterError(self.name, name, f"an array of shape {shape}",
                                     f"shape {M.shape}")
            if not np.all(np.isfinite(M)):
                raise ParameterError(self.name, name, "finite entries", "non-finite entries")

    def closed_loop(self, plant: NamedStateSpace) -> NamedStateSpace:
        raise ModelStructureError(
            f"controller '{self.name}' is discrete (period {self.sample_time_s:g} s, one period "
            f"of computation delay) and has no continuous-time closed loop: evaluate it with "
            f"ridelab.analysis.evaluate_sampled")


def control_input_columns(plant: NamedStateSpace,
                          control_inputs: Sequence[str] = S.CONTROL_INPUTS) -> list[int]:
    return plant.index("input", list(control_inputs))


def design_inputs(plant: NamedStateSpace, control_inputs: Sequence[str] | None = None,
                  disturbance_inputs: Sequence[str] | None = None
                  ) -> tuple[tuple[str, ...], tuple[str, ...]]:
    """The control inputs u and the disturbance inputs w a designer uses on ``plant``.

    Given names are checked against the plant's inputs (:class:`ParameterError` naming
    ``control_inputs`` / ``disturbance_inputs``). Defaults: ``plant.meta["control_inputs"]``
    and ``plant.meta["noise_inputs"]`` (every plant of :mod:`ridelab.models` records them;
    :func:`ridelab.models.road_driven` too), else the paper's ``force_front_n``,
    ``force_rear_n`` and ``road_noise``. The exact-delay input ``road_noise_rear`` cannot be a
    separate disturbance (it is ``road_noise`` delayed): :class:`ModelStructureError`.
    """
    if control_inputs is None:
        controls = tuple(plant.meta.get("control_inputs", ())) or S.CONTROL_INPUTS
        field_u = "meta['control_inputs']"
    else:
        controls, field_u = tuple(control_inputs), "control_inputs"
    if disturbance_inputs is None:
        noise = tuple(plant.meta.get("noise_inputs", ())) or (S.ROAD_NOISE,)
        field_w = "meta['noise_inputs']"
    else:
        noise, field_w = tuple(disturbance_inputs), "disturbance_inputs"
    if S.ROAD_NOISE_REAR in noise:
        raise ModelStructureError(
            "the design needs the Pade rear-delay model (rear_delay='pade'): with the exact "
            f"delay the rear road is '{S.ROAD_NOISE}' delayed, not a separate disturbance")
    for field_name, names in ((field_u, controls), (field_w, noise)):
        missing = [n for n in names if n not in plant.input_names]
        if not (missing or not names or len(set(names)) != len(names)):
            continue
        if field_name.startswith("meta"):
            raise ModelStructureError(
                f"the plant's {field_name} (default {list(names)}) are not distinct inputs of "
                f"it ({', '.join(plant.input_names)}): drive its road inputs with "
                "ridelab.models.road_driven, or name control_inputs= / disturbance_inputs=")
        raise ParameterError("design", field_name, "distinct inputs of the plant "
                             f"({', '.join(plant.input_names)})", list(names))
    overlap = [n for n in controls if n in noise]
    if overlap:
        raise ParameterError("design", "disturbance_inputs", "inputs other than the control "
                             "inputs", overlap)
    return controls, noise
