"""Block interfaces the simulator wires together: controllers and actuators.

A block may own continuous states that the simulator integrates with the plant in the same
RK4 step. A block that also has a compiled twin in :mod:`auvkit.core` says so through
``compiled_spec()``; the simulator then runs the whole loop in the compiled core.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

__all__ = [
    "Actuator",
    "CompiledSpec",
    "ConstantWrench",
    "Controller",
    "FunctionController",
    "IdealActuator",
]


@dataclass(frozen=True)
class CompiledSpec:
    """How to run a block in the compiled core: its kind code and flat parameters."""

    kind: int
    params: np.ndarray


class Controller(ABC):
    """A controller block: maps time, plant state x and own state xc to the wrench tau.

    ``x`` is the 13-state ``[p_n, q, nu]`` (see :mod:`auvkit.core.layout`). Subclasses
    override :meth:`output` and, when they have states, ``n_states``, :meth:`initial_state`
    and :meth:`derivative`; logged values come from :meth:`signals`.
    """

    n_states: int = 0
    signal_names: tuple[str, ...] = ()

    def initial_state(self) -> np.ndarray:
        """Initial controller state (length ``n_states``)."""
        return np.zeros(self.n_states)

    @abstractmethod
    def output(self, t: float, x: np.ndarray, xc: np.ndarray) -> np.ndarray:
        """Commanded wrench (6,) in N and N m, body frame."""

    def derivative(self, t: float, x: np.ndarray, xc: np.ndarray) -> np.ndarray:
        """Rates of the controller states."""
        return np.zeros(self.n_states)

    def signals(self, t: float, x: np.ndarray, xc: np.ndarray) -> np.ndarray:
        """Values to log at each grid point, named by ``signal_names``."""
        return np.zeros(len(self.signal_names))

    def compiled_spec(self) -> CompiledSpec | None:
        """The compiled twin, or None (then the simulator runs this block in Python)."""
        return None


class FunctionController(Controller):
    """Wrap a plain callable ``f(t, x) -> tau`` (user-written controllers)."""

    def __init__(self, func: Callable[[float, np.ndarray], np.ndarray]) -> None:
        self.func = func

    def output(self, t: float, x: np.ndarray, xc: np.ndarray) -> np.ndarray:
        """tau = f(t, x)."""
        return np.asarray(self.func(t, x), dtype=float)


class ConstantWrench(Controller):
    """Open loop: a constant body wrench (N, N m)."""

    def __init__(self, tau: np.ndarray) -> None:
        self.tau = np.asarray(tau, dtype=float).reshape(6)

    def output(self, t: float, x: np.ndarray, xc: np.ndarray) -> np.ndarray:
        """The constant wrench."""
        return self.tau.copy()

    def compiled_spec(self) -> CompiledSpec:
        """Kind CONSTANT of :mod:`auvkit.core.control_kernels`."""
        from auvkit.core.control_kernels import CONSTANT

        return CompiledSpec(CONSTANT, self.tau.copy())


class Actuator:
    """Maps the commanded wrench to the applied wrench (thrusters, limits, failures)."""

    #: names of the per-thruster forces it reports (N)
    force_names: tuple[str, ...] = ()

    def apply(self, t: float, tau_cmd: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(applied wrench (6,), thruster forces (n,))."""
        return np.asarray(tau_cmd, dtype=float), np.zeros(len(self.force_names))

    def compiled_spec(self) -> CompiledSpec | None:
        """The compiled twin in :mod:`auvkit.core.actuator_kernels`, or None."""
        return None


class IdealActuator(Actuator):
    """The commanded wrench is applied exactly."""

    def compiled_spec(self) -> CompiledSpec:
        """Kind IDEAL."""
        from auvkit.core.actuator_kernels import IDEAL

        return CompiledSpec(IDEAL, np.zeros(1))
