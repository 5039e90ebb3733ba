"""Adaptive trajectory tracking with a quaternion attitude error (paper Sec. 4, eqs. 19-26).

One sign convention throughout (every error is actual minus desired; the derivation that
V' <= 0 is in docs/control.md):

* y~ = [R^T (p - p_d); eps~], q~ = conj(q_d) * q with scalar part >= 0          (eq. 19)
* nu~ = nu - nu_d with nu_d = [R^T p_d'; R~^T omega_d] in the body frame          (eq. 20)
* s = nu~ + Lambda y~ = nu - nu_r, with the reference velocity nu_r = nu_d - Lambda y~ (eq. 21)
* tau = Phi theta_hat - K_D s                                                     (eq. 23)
* theta_hat' = -Gamma Phi^T s   (+ sigma-modification, dead zone, projection)     (eq. 25)
* V = 1/2 s^T M s + 1/2 theta~^T Gamma^-1 theta~, theta~ = theta_hat - theta      (eq. 26)

The regressor Phi comes from :class:`~auvkit.control.regressor.RegressorTerms` (the model's
structure) in one of two modes: ``"reference"`` (Slotine & Li: Phi(nu, nu_r, nu_r'), for which
V' = -s^T (K_D + D(nu)) s <= 0 when the plant has the regressor's structure) or ``"desired"``
(the paper's desired-state regressor Phi(nu_d, nu_d'), eq. 43).

The adaptation states theta_hat are controller states: the simulator integrates them with
the plant in the same RK4 step. The compiled twin is :mod:`auvkit.core.adaptive_kernels`.

Examples
--------
The paper's 5-DOF case (Table 6 gains, eq. 44 circle):

>>> import numpy as np
>>> from auvkit import load_vehicle
>>> from auvkit.control import AdaptiveTrackingController, RegressorTerms
>>> from auvkit.guidance import Circle
>>> from auvkit.sim import simulate, make_state
>>> plant = load_vehicle("bandara")
>>> dofs = ("surge", "sway", "heave", "pitch", "yaw")
>>> terms = RegressorTerms.from_model(dofs, linear_damping=False)   # theta of eq. (43)
>>> ctrl = AdaptiveTrackingController(
...     Circle.paper(), terms, kd=[10, 15, 40, 10, 10], lam=[45, 15, 20, 20, 20],
...     gamma=[170, 15, 30, 20, 30, 20, 10, 10, 10, 10], theta0=terms.values(plant),
...     regressor="desired")
>>> ctrl.n_states                                                 # theta_hat
10

A 4-DOF use driven by a guidance law (surge speed and attitude; Lambda = 0 on surge makes it a
speed loop):

>>> from auvkit.guidance import SetpointReference
>>> ref = SetpointReference()
>>> terms4 = RegressorTerms.for_vehicle(plant, ("surge", "roll", "pitch", "yaw"))
>>> ctrl4 = AdaptiveTrackingController(ref, terms4, kd=[20, 2, 2, 2], lam=[0, 1, 1, 1],
...                                    gamma=np.full(terms4.n, 0.5), theta0=terms4.values(plant))
>>> ref.set_body(position=[0, 0, 0], attitude=[0.0, 0.1, 0.5], nu=[0.4, 0, 0, 0, 0, 0])
>>> tau = ctrl4.output(0.0, make_state(), ctrl4.initial_state())
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from auvkit.control.regressor import DOF_NAMES, RegressorTerms
from auvkit.core import adaptive_kernels as ak
from auvkit.core.control_kernels import ADAPTIVE
from auvkit.errors import ConfigError
from auvkit.guidance.trajectories import Reference, ReferenceProvider
from auvkit.model.kinematics import quat_conj, quat_mul, quat_to_rot
from auvkit.model.vehicle import Vehicle
from auvkit.sim.blocks import CompiledSpec, Controller

__all__ = ["AdaptiveTrackingController", "FixedModelController", "TrackingErrors"]

SIGNAL_NAMES = (
    "V",
    "V1",
    "V2",
    "position_error",
    "attitude_error",
    "velocity_error",
    "angular_velocity_error",
    "s_norm",
)


@dataclass(frozen=True, eq=False)
class TrackingErrors:
    """Everything the control law computes at one instant (6-vectors over all DOFs).

    y (y~, eq. 19), nu_d (body frame), nu_d_dot, nu_r, nu_r_dot, s (eq. 21), q_err (q~),
    reference (the :class:`Reference`), nu_des / nu_des_dot (nu_d, nu_d' in the desired body
    frame, for the desired-state regressor) and k = R^T e_z (k_des = R_d^T e_z).
    """

    reference: Reference
    y: np.ndarray
    q_err: np.ndarray
    nu_d: np.ndarray
    nu_d_dot: np.ndarray
    nu_r: np.ndarray
    nu_r_dot: np.ndarray
    s: np.ndarray
    nu_des: np.ndarray
    nu_des_dot: np.ndarray
    k: np.ndarray
    k_des: np.ndarray


def _per(
    values: Sequence[float] | float | None, n: int, what: str, *, positive: bool = False, nonneg: bool = False
) -> np.ndarray:
    arr = np.asarray(values, dtype=float)
    if arr.ndim == 0:
        arr = np.full(n, float(arr))
    if arr.shape != (n,) or not np.all(np.isfinite(arr) | (arr == np.inf)):
        raise ConfigError(
            f"{what} needs {n} values (one per {'DOF' if n <= 6 else 'parameter'}), got {values!r}"
        )
    if positive and np.any(arr <= 0):
        raise ConfigError(f"{what} must be positive, got {arr.tolist()}")
    if nonneg and np.any(arr < 0):
        raise ConfigError(f"{what} must be non-negative, got {arr.tolist()}")
    return arr


class AdaptiveTrackingController(Controller):
    """The adaptive tracking controller (eqs. 19-25) for a chosen set of DOFs.

    Parameters
    ----------
    reference : ReferenceProvider
        A :class:`~auvkit.guidance.Trajectory` or any object with ``reference(t, x)`` (a
        guidance block, :class:`~auvkit.guidance.SetpointReference`).
    terms : RegressorTerms
        The controlled DOFs and the unknown parameters theta (the model's structure).
    kd : per controlled DOF
        K_D (N s/m, N m s/rad), positive.
    lam : per controlled DOF
        Lambda (1/s), non-negative (0: a pure velocity loop on that DOF).
    gamma : per parameter
        Gamma, the adaptation gains (units of theta^2 per (N m/s) s), non-negative.
    theta0 : per parameter
        theta_hat(0), the initial estimate (e.g. ``terms.values(nominal_vehicle)``).
    regressor : {"reference", "desired"}
        Slotine-Li Phi(nu, nu_r, nu_r') or the paper's Phi(nu_d, nu_d') of eq. (43).
    adapt : bool
        False freezes theta_hat = theta0 (the fixed-model baseline; no controller states).
    projection : bool
        Keep each estimate inside [lower, upper] (default: masses > 0, damping >= 0).
    lower, upper : per parameter, optional
        Projection bounds; :meth:`RegressorTerms.physical_bounds` by default.
    dead_zone : float
        No adaptation while |s| <= dead_zone (robustness to noise).
    sigma : float
        sigma-modification: theta_hat' = -Gamma (Phi^T s + sigma (theta_hat - theta0)).
    tau_max : per controlled DOF, optional
        Saturation of the commanded wrench |tau_i| <= tau_max_i (N, N m); the actuator limit
        that tames a stiff start. The Lyapunov argument holds only while unsaturated.
    lyapunov_mass : (6, 6), optional
        The mass matrix used in the logged V (eq. 26); defaults to the M implied by theta0
        on the mass terms (give the plant's true M to log the true V).
    theta_true : per parameter, optional
        The true theta used in the logged V2 (defaults to theta0).
    """

    signal_names = SIGNAL_NAMES

    def __init__(
        self,
        reference: ReferenceProvider,
        terms: RegressorTerms,
        *,
        kd: Sequence[float],
        lam: Sequence[float],
        gamma: Sequence[float] | float,
        theta0: Sequence[float],
        regressor: str = "reference",
        adapt: bool = True,
        projection: bool = True,
        lower: Sequence[float] | None = None,
        upper: Sequence[float] | None = None,
        dead_zone: float = 0.0,
        sigma: float = 0.0,
        tau_max: Sequence[float] | float | None = None,
        lyapunov_mass: np.ndarray | None = None,
        theta_true: Sequence[float] | None = None,
    ) -> None:
        if not hasattr(reference, "reference"):
            raise ConfigError(f"reference must be a trajectory or provide reference(t, x), got {reference!r}")
        if regressor not in ("reference", "desired"):
            raise ConfigError(
                f"regressor must be 'reference' (Slotine-Li) or 'desired' (paper eq. 43), got {regressor!r}"
            )
        self.ref = reference
        self.terms = terms
        self.dofs = terms.dofs
        nd, npar = len(self.dofs), terms.n
        self.kd = _per(kd, nd, "kd", positive=True)
        self.lam = _per(lam, nd, "lam", nonneg=True)
        self.gamma = _per(gamma, npar, "gamma", nonneg=True)
        self.theta0 = _per(theta0, npar, "theta0")
        self.regressor = regressor
        self.adapt = bool(adapt)
        self.projection = bool(projection)
        lo, hi = terms.physical_bounds()
        self.lower = lo if lower is None else _per(lower, npar, "lower")
        self.upper = hi if upper is None else _per(upper, npar, "upper")
        if np.any(self.lower > self.upper):
            raise ConfigError("projection bounds: lower > upper for some parameter")
        if self.projection and np.any((self.theta0 < self.lower) | (self.theta0 > self.upper)):
            bad = [
                n
                for n, t, a, b in zip(terms.names, self.theta0, self.lower, self.upper, strict=True)
                if not a <= t <= b
            ]
            raise ConfigError(f"theta0 outside the projection bounds for {', '.join(bad)}")
        if not (np.isfinite(dead_zone) and dead_zone >= 0 and np.isfinite(sigma) and sigma >= 0):
            raise ConfigError(f"dead_zone and sigma must be non-negative, got {dead_zone!r}, {sigma!r}")
        self.dead_zone = float(dead_zone)
        self.sigma = float(sigma)
        self.tau_max = None if tau_max is None else _per(tau_max, nd, "tau_max", positive=True)
        if lyapunov_mass is None:
            M = np.zeros((6, 6))
            for t, th in zip(terms.terms, self.theta0, strict=True):
                if t.kind == "mass":
                    M[t.i, t.j] = M[t.j, t.i] = th
            lyapunov_mass = M
        self.lyapunov_mass = np.asarray(lyapunov_mass, dtype=float).reshape(6, 6)
        self.theta_true = self.theta0.copy() if theta_true is None else _per(theta_true, npar, "theta_true")
        self.n_states = npar if self.adapt else 0
        # full-DOF gain vectors (zero on uncontrolled DOFs)
        self._lam6 = np.zeros(6)
        self._kd6 = np.zeros(6)
        self._lam6[list(self.dofs)] = self.lam
        self._kd6[list(self.dofs)] = self.kd

    # ---- construction helpers ----------------------------------------------------------
    @classmethod
    def for_vehicle(
        cls,
        nominal: Vehicle,
        reference: ReferenceProvider,
        dofs: Sequence[int | str] = (0, 1, 2, 3, 4, 5),
        **kwargs: object,
    ) -> AdaptiveTrackingController:
        """Terms from ``nominal``'s model structure and theta_hat(0) = its parameters."""
        terms = RegressorTerms.for_vehicle(nominal, dofs)
        kwargs.setdefault("theta0", terms.values(nominal))
        kwargs.setdefault("lyapunov_mass", nominal.mass_matrix())
        return cls(reference, terms, **kwargs)  # type: ignore[arg-type]

    def fixed_model(self) -> FixedModelController:
        """The baseline with the same gains, theta = theta0 fixed (no adaptation)."""
        return FixedModelController(
            self.ref,
            self.terms,
            kd=self.kd,
            lam=self.lam,
            theta0=self.theta0,
            regressor=self.regressor,
            tau_max=self.tau_max,
            lyapunov_mass=self.lyapunov_mass,
            theta_true=self.theta_true,
        )

    @property
    def dof_names(self) -> tuple[str, ...]:
        """Names of the controlled DOFs."""
        return tuple(DOF_NAMES[i] for i in self.dofs)

    def initial_state(self) -> np.ndarray:
        """theta_hat(0) = theta0 (empty when not adapting)."""
        return self.theta0.copy() if self.adapt else np.zeros(0)

    # ---- the control law (numpy reference implementation) ------------------------------
    def errors(self, t: float, x: np.ndarray) -> TrackingErrors:
        """y~, nu_d, nu_r, nu_r', s and the reference at (t, x) (eqs. 19-21)."""
        ref = self.ref.reference(t, x)
        q = x[3:7]
        nu = x[7:13]
        R = quat_to_rot(q)
        Rd = quat_to_rot(ref.quaternion)
        qe = quat_mul(quat_conj(ref.quaternion), q)
        if qe[0] < 0:
            qe = -qe
        w = nu[3:]
        v_d = R.T @ ref.velocity
        w_d = R.T @ (Rd @ ref.angular_velocity)
        nu_d = np.concatenate([v_d, w_d])
        nu_d_dot = np.concatenate(
            [
                R.T @ ref.acceleration - np.cross(w, v_d),
                R.T @ (Rd @ ref.angular_acceleration) - np.cross(w, w_d),
            ]
        )
        y1 = R.T @ (x[:3] - ref.position)
        y = np.concatenate([y1, qe[1:]])
        nu_t = nu - nu_d
        dy = np.concatenate(
            [nu_t[:3] - np.cross(w, y1), 0.5 * (qe[0] * nu_t[3:] + np.cross(qe[1:], nu_t[3:]))]
        )
        nu_r = nu_d - self._lam6 * y
        nu_r_dot = nu_d_dot - self._lam6 * dy
        s = nu - nu_r
        return TrackingErrors(
            ref,
            y,
            qe,
            nu_d,
            nu_d_dot,
            nu_r,
            nu_r_dot,
            s,
            ref.body_velocity,
            ref.body_acceleration,
            R[2, :].copy(),
            Rd[2, :].copy(),
        )

    def regressor_matrix(self, t: float, x: np.ndarray, e: TrackingErrors | None = None) -> np.ndarray:
        """Phi at (t, x) in the chosen mode (len(dofs) x n)."""
        e = e or self.errors(t, x)
        if self.regressor == "reference":
            return self.terms.matrix(e.nu_r_dot, x[7:13], e.nu_r, e.k)
        return self.terms.matrix(e.nu_des_dot, e.nu_des, e.nu_des, e.k_des)

    def _theta(self, xc: np.ndarray) -> np.ndarray:
        return xc if self.adapt else self.theta0

    def output(self, t: float, x: np.ndarray, xc: np.ndarray) -> np.ndarray:
        """tau = Phi theta_hat - K_D s (eq. 23), saturated if ``tau_max``; zero on uncontrolled DOFs."""
        e = self.errors(t, x)
        Phi = self.regressor_matrix(t, x, e)
        d = list(self.dofs)
        tau = np.zeros(6)
        tau[d] = Phi @ self._theta(xc) - self.kd * e.s[d]
        if self.tau_max is not None:
            tau[d] = np.clip(tau[d], -self.tau_max, self.tau_max)
        return tau

    def derivative(self, t: float, x: np.ndarray, xc: np.ndarray) -> np.ndarray:
        """theta_hat' = -Gamma (Phi^T s + sigma (theta_hat - theta0)), dead zone, projection (eq. 25)."""
        if not self.adapt:
            return np.zeros(0)
        e = self.errors(t, x)
        s = e.s[list(self.dofs)]
        if np.linalg.norm(s) <= self.dead_zone:
            rate = np.zeros(self.terms.n)
        else:
            Phi = self.regressor_matrix(t, x, e)
            rate = -self.gamma * (Phi.T @ s + self.sigma * (xc - self.theta0))
        if self.projection:
            stop = ((xc <= self.lower) & (rate < 0)) | ((xc >= self.upper) & (rate > 0))
            rate = np.where(stop, 0.0, rate)
        return rate

    def signals(self, t: float, x: np.ndarray, xc: np.ndarray) -> np.ndarray:
        """V (eq. 26), V1 = 1/2 s^T M s, V2 = 1/2 theta~^T Gamma^-1 theta~, and error norms.

        position_error |p - p_d| (m), attitude_error 2 atan2(|eps~|, |eta~|) (rad),
        velocity_error |v - v_d| (m/s), angular_velocity_error |omega - omega_d| (rad/s),
        s_norm |s| over the controlled DOFs.
        """
        e = self.errors(t, x)
        d = list(self.dofs)
        s = e.s[d]
        v1 = 0.5 * float(s @ self.lyapunov_mass[np.ix_(d, d)] @ s)
        v2 = 0.0
        if self.adapt:
            g = self.gamma > 0
            th = (xc - self.theta_true)[g]
            v2 = 0.5 * float(np.sum(th * th / self.gamma[g]))
        nu_t = x[7:13] - e.nu_d
        return np.array(
            [
                v1 + v2,
                v1,
                v2,
                float(np.linalg.norm(x[:3] - e.reference.position)),
                2.0 * float(np.arctan2(np.linalg.norm(e.q_err[1:]), abs(e.q_err[0]))),
                float(np.linalg.norm(nu_t[:3])),
                float(np.linalg.norm(nu_t[3:])),
                float(np.linalg.norm(s)),
            ]
        )

    # ---- compiled twin -----------------------------------------------------------------
    def compiled_spec(self) -> CompiledSpec | None:
        """Kind ADAPTIVE of :mod:`auvkit.core.control_kernels` (None if the reference has no twin)."""
        ref_data = self.ref.compiled_data()
        if ref_data is None:
            return None
        npar = self.terms.n
        nz = 13 + self.n_states
        ref_off = ak.H_TERMS + ak.TW * npar
        work = ref_off + ref_data.shape[0]
        cp = np.zeros(work + ak.N_WORK_FIXED + nz + npar)
        cp[ak.H_NDOF] = len(self.dofs)
        cp[ak.H_NPAR] = npar
        cp[ak.H_MODE] = ak.REFERENCE if self.regressor == "reference" else ak.DESIRED
        cp[ak.H_ADAPT] = float(self.adapt)
        cp[ak.H_PROJ] = float(self.projection)
        cp[ak.H_DEADZONE] = self.dead_zone
        cp[ak.H_SIGMA] = self.sigma
        cp[ak.H_SAT] = float(self.tau_max is not None)
        cp[ak.H_REF] = ref_off
        cp[ak.H_WORK] = work
        cp[ak.H_NZ] = nz
        cp[ak.H_DOFS : ak.H_DOFS + len(self.dofs)] = self.dofs
        cp[ak.H_LAM : ak.H_LAM + 6] = self._lam6
        cp[ak.H_KD : ak.H_KD + 6] = self._kd6
        if self.tau_max is not None:
            tm = np.full(6, np.inf)
            tm[list(self.dofs)] = self.tau_max
            cp[ak.H_TAUMAX : ak.H_TAUMAX + 6] = tm
        cp[ak.H_MLYAP : ak.H_MLYAP + 36] = self.lyapunov_mass.ravel()
        for k, t in enumerate(self.terms.terms):
            b = ak.H_TERMS + ak.TW * k
            cp[b : b + ak.TW] = [
                t.code,
                t.i,
                t.j,
                float(t.coriolis),
                self.gamma[k],
                self.lower[k],
                self.upper[k],
                self.theta0[k],
                self.theta_true[k],
            ]
        cp[ref_off:work] = ref_data
        return CompiledSpec(ADAPTIVE, cp)

    @staticmethod
    def reference_offset(spec: CompiledSpec) -> int:
        """Offset of the reference data in ``spec.params``.

        A compiled guidance kernel with a SETPOINT reference writes the 19 values of
        :mod:`auvkit.core.trajectory_kernels` at ``offset + POS``.
        """
        return int(spec.params[ak.H_REF])


class FixedModelController(AdaptiveTrackingController):
    """The fixed-model baseline: the same law with theta = theta0 fixed (no adaptation).

    With the reference-velocity regressor this is computed torque on the nominal model
    (tau = M0 nu_r' + C0 nu_r + D0 nu_r + g0 - K_D s), a PD on s plus nominal feedforward.
    """

    def __init__(
        self,
        reference: ReferenceProvider,
        terms: RegressorTerms,
        *,
        kd: Sequence[float],
        lam: Sequence[float],
        theta0: Sequence[float],
        regressor: str = "reference",
        tau_max: Sequence[float] | float | None = None,
        lyapunov_mass: np.ndarray | None = None,
        theta_true: Sequence[float] | None = None,
    ) -> None:
        super().__init__(
            reference,
            terms,
            kd=kd,
            lam=lam,
            gamma=np.zeros(terms.n),
            theta0=theta0,
            regressor=regressor,
            adapt=False,
            projection=False,
            tau_max=tau_max,
            lyapunov_mass=lyapunov_mass,
            theta_true=theta_true,
        )
