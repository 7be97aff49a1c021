"""A small named state-space type: matrices plus the names of states, inputs and outputs.

Code picks channels by name through :meth:`NamedStateSpace.index`; nobody slices matrices by
hand outside this module.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any, Iterable, Mapping, Sequence

import numpy as np

from .._validation import frozen_array as _frozen
from .._validation import frozen_reduce
from ..errors import ParameterError, RidelabError


def _python_control():
    try:
        import control
    except ImportError:  # pragma: no cover - the test extra installs it
        raise ParameterError("NamedStateSpace", "python-control",
                             "installed (pip install 'ridelab[interop]')",
                             "not importable") from None
    return control


@dataclass(frozen=True, eq=False)
class NamedStateSpace:
    """Continuous-time LTI system dx/dt = A x + B u, y = C x + D u, with named channels.

    Attributes are read-only arrays. ``meta`` holds free-form facts about the model (its
    kind, the rear-wheel delay, the parameters it was built from).
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    state_names: tuple[str, ...]
    input_names: tuple[str, ...]
    output_names: tuple[str, ...]
    meta: Mapping[str, Any] = field(default_factory=dict)

    #: pickled through the constructor, ``meta`` as a plain dict (:func:`frozen_reduce`)
    __reduce_ex__ = frozen_reduce

    def __post_init__(self):
        for name in ("A", "B", "C", "D"):
            object.__setattr__(self, name, _frozen(getattr(self, name)))
        for name in ("state_names", "input_names", "output_names"):
            object.__setattr__(self, name, tuple(getattr(self, name)))
        object.__setattr__(self, "meta", MappingProxyType(dict(self.meta)))
        n, m, p = len(self.state_names), len(self.input_names), len(self.output_names)
        expected = {"A": (n, n), "B": (n, m), "C": (p, n), "D": (p, m)}
        for name, shape in expected.items():
            if getattr(self, name).shape != shape:
                raise ParameterError("NamedStateSpace", name, f"an array of shape {shape} "
                                     "(the number of names implies it)",
                                     f"shape {getattr(self, name).shape}")
        for field_name in ("state_names", "input_names", "output_names"):
            names = getattr(self, field_name)
            if len(set(names)) != len(names):
                raise ParameterError("NamedStateSpace", field_name, "distinct channel names",
                                     names)

    # -- sizes -----------------------------------------------------------------------------
    @property
    def n_states(self) -> int:
        return len(self.state_names)

    @property
    def n_inputs(self) -> int:
        return len(self.input_names)

    @property
    def n_outputs(self) -> int:
        return len(self.output_names)

    # -- channel look-up -------------------------------------------------------------------
    def index(self, kind: str, names: str | Iterable[str]) -> list[int] | int:
        """Indices of named channels; ``kind`` is ``"state"``, ``"input"`` or ``"output"``.

        A single name gives an int, an iterable of names gives a list.
        """
        tables = {"state": self.state_names, "input": self.input_names,
                  "output": self.output_names}
        if kind not in tables:
            raise ParameterError("NamedStateSpace.index", "kind", f"one of {tuple(tables)}", kind)
        table = tables[kind]
        single = isinstance(names, str)
        wanted = [names] if single else list(names)
        out = []
        for name in wanted:
            try:
                out.append(table.index(name))
            except ValueError:
                raise RidelabError(f"unknown {kind} {name!r}; known {kind}s: "
                                   f"{', '.join(table)}") from None
        return out[0] if single else out

    def select(self, inputs: Sequence[str] | None = None,
               outputs: Sequence[str] | None = None) -> "NamedStateSpace":
        """The same system restricted to some inputs and outputs (states unchanged)."""
        ii = list(range(self.n_inputs)) if inputs is None else self.index("input", inputs)
        oo = list(range(self.n_outputs)) if outputs is None else self.index("output", outputs)
        return NamedStateSpace(self.A, self.B[:, ii], self.C[oo], self.D[np.ix_(oo, ii)],
                               self.state_names, [self.input_names[i] for i in ii],
                               [self.output_names[i] for i in oo], self.meta)

    def with_feedback(self, K: np.ndarray, control_inputs: Sequence[str]) -> "NamedStateSpace":
        """Close the loop u = K x on the named control inputs.

        The result keeps the remaining inputs (e.g. the road noise) and the outputs, with
        A + B_u K and C + D_u K.
        """
        K = np.asarray(K, dtype=float)
        cu = self.index("input", control_inputs)
        if K.shape != (len(cu), self.n_states):
            raise ParameterError("NamedStateSpace.with_feedback", "K", f"an array of shape "
                                 f"{(len(cu), self.n_states)} (control inputs x states)",
                                 f"shape {K.shape}")
        rest = [i for i in range(self.n_inputs) if i not in cu]
        A = self.A + self.B[:, cu] @ K
        C = self.C + self.D[:, cu] @ K
        meta = dict(self.meta)
        meta["closed_loop_inputs"] = tuple(control_inputs)
        return NamedStateSpace(A, self.B[:, rest], C, self.D[:, rest], self.state_names,
                               [self.input_names[i] for i in rest], self.output_names, meta)

    def renamed(self, states: Mapping[str, str] | None = None,
                inputs: Mapping[str, str] | None = None,
                outputs: Mapping[str, str] | None = None) -> "NamedStateSpace":
        """The same system with some channels renamed (``{old: new}`` per kind; an unknown
        old name is a :class:`~ridelab.errors.ParameterError`)."""
        def apply(kind, names, mapping):
            mapping = dict(mapping or {})
            unknown = [old for old in mapping if old not in names]
            if unknown:
                raise ParameterError("NamedStateSpace.renamed", kind,
                                     f"names among {list(names)}", unknown)
            return [mapping.get(x, x) for x in names]
        return NamedStateSpace(self.A, self.B, self.C, self.D,
                               apply("states", self.state_names, states),
                               apply("inputs", self.input_names, inputs),
                               apply("outputs", self.output_names, outputs), self.meta)

    def transform(self, T: np.ndarray, state_names: Sequence[str],
                  meta: Mapping[str, Any] | None = None) -> "NamedStateSpace":
        """Change of coordinates z = T x with T invertible (square)."""
        T = np.asarray(T, dtype=float)
        if T.shape != (self.n_states, self.n_states) or len(state_names) != self.n_states:
            raise ParameterError("NamedStateSpace.transform", "T", f"a square array of shape "
                                 f"{(self.n_states, self.n_states)} with as many state names",
                                 f"shape {T.shape} with {len(state_names)} names")
        try:
            Ti = np.linalg.inv(T)
        except np.linalg.LinAlgError:
            raise ParameterError("NamedStateSpace.transform", "T", "an invertible matrix",
                                 "a singular matrix") from None
        return NamedStateSpace(T @ self.A @ Ti, T @ self.B, self.C @ Ti, self.D, state_names,
                               self.input_names, self.output_names,
                               self.meta if meta is None else meta)

    # -- python-control ----------------------------------------------------------------------
    def to_control(self, name: str | None = None):
        """This model as a continuous-time python-control ``StateSpace``: the same matrices
        (float64, exactly) and the channel names as its ``state_labels``, ``input_labels``
        and ``output_labels``. python-control is optional (``pip install "ridelab[interop]"``).
        """
        control = _python_control()
        return control.ss(np.array(self.A), np.array(self.B), np.array(self.C),
                          np.array(self.D), states=list(self.state_names),
                          inputs=list(self.input_names), outputs=list(self.output_names),
                          name=name or str(self.meta.get("kind", "ridelab")))

    @classmethod
    def from_control(cls, sys: Any, meta: Mapping[str, Any] | None = None) -> "NamedStateSpace":
        """A model from a continuous-time python-control ``StateSpace``; its labels become the
        channel names (python-control's defaults ``x[0]``, ``u[0]`` ... stay as they are, so
        name the channels first where they matter)."""
        control = _python_control()
        if not isinstance(sys, control.StateSpace):
            raise ParameterError("NamedStateSpace.from_control", "sys", "a control.StateSpace",
                                 type(sys).__name__)
        if sys.dt not in (0, None):
            raise ParameterError("NamedStateSpace.from_control", "sys.dt",
                                 "0 (a continuous-time system)", sys.dt)
        out_meta = {"kind": "from_control", "name": sys.name}
        out_meta.update(meta or {})
        return cls(sys.A, sys.B, sys.C, sys.D, sys.state_labels, sys.input_labels,
                   sys.output_labels, out_meta)

    def evaluate_outputs(self, x: np.ndarray, u: np.ndarray | None = None) -> np.ndarray:
        """y = C x + D u for states in the last axis."""
        y = np.asarray(x) @ self.C.T
        if u is not None:
            y = y + np.asarray(u) @ self.D.T
        return y

    def __repr__(self) -> str:
        return (f"NamedStateSpace({self.meta.get('kind', 'lti')}: {self.n_states} states, "
                f"inputs {list(self.input_names)}, {self.n_outputs} outputs)")
