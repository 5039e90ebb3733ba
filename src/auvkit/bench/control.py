"""Control benchmarks: one compiled closed-loop step with adaptation, and the 630 s circle."""

from __future__ import annotations

import time

import numpy as np

from auvkit.bench import Figure, benchmark


def _loop_inputs(built, controller, x0, n_steps):  # type: ignore[no-untyped-def]
    from auvkit.core.actuator_kernels import IDEAL

    spec = controller.compiled_spec()
    p = built.plant.params()
    z0 = np.concatenate([x0, controller.initial_state()])
    n = n_steps + 1
    arrays = (
        np.zeros((n, z0.shape[0])),
        np.zeros((n, 6)),
        np.zeros((n, 6)),
        np.zeros((n, 0)),
        np.zeros((n, len(controller.signal_names))),
    )
    return z0, p, spec, IDEAL, np.zeros(1), arrays


def _time_loop(built, controller, x0, dt: float, n_steps: int, repeat: int = 3) -> float:  # type: ignore[no-untyped-def]
    """Best wall time (s) of ``run_closed_loop`` over ``n_steps`` after a warm-up call."""
    from auvkit.core.closed_loop import run_closed_loop

    z0, p, spec, akind, ap, (z, tc, ta, f, sig) = _loop_inputs(built, controller, x0, n_steps)
    run_closed_loop(z0, p, spec.kind, spec.params, akind, ap, 0.0, dt, 10, False, 1e9, 1e9, z, tc, ta, f, sig)
    best = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        n_valid = run_closed_loop(
            z0, p, spec.kind, spec.params, akind, ap, 0.0, dt, n_steps, False, 1e9, 1e9, z, tc, ta, f, sig
        )
        best = min(best, time.perf_counter() - t0)
        assert n_valid == n_steps + 1
    return float(best)


@benchmark("control")
def control_step() -> list[Figure]:
    """Closed-loop RK4 step (plant + adaptive controller + adaptation) and the 630 s circle."""
    from auvkit.control import AdaptiveTrackingController
    from auvkit.experiments.circle import _scenario
    from auvkit.guidance import Harmonic, RotatingAttitude
    from auvkit.model.loader import load_vehicle
    from auvkit.sim.simulator import simulate
    from auvkit.sim.state import make_state

    _, built = _scenario()
    c = built.controller
    dt = 0.01
    n_circle = int(round(built.simulate_kwargs["t_final"] / dt))
    t_circle = _time_loop(built, c, built.x0, dt, n_circle)

    # the full 6-DOF model: 37 parameters, Slotine-Li regressor, Coriolis and restoring terms
    bandara = load_vehicle("bandara")
    ref = Harmonic(
        [0, 0, 0],
        [3, 3, 1],
        [0, np.pi / 2, 0],
        0.1,
        attitude=RotatingAttitude((0, 0, 0), (0, 0.3, 1.0), amplitude=0.8, frequency=0.2),
    )
    c6 = AdaptiveTrackingController.for_vehicle(
        bandara.scaled(mass=1.2), ref, kd=[30, 30, 30, 3, 3, 3], lam=[1] * 6, gamma=1.0
    )
    r0 = ref.reference(0.0)
    x6 = make_state(r0.position, r0.quaternion, r0.body_velocity)

    class _B:  # the plant holder _loop_inputs expects
        plant = bandara

    n6 = 20_000
    t6 = _time_loop(_B, c6, x6, dt, n6)

    # the whole 630 s circle through simulate() (validation, storage, result object)
    built.run()
    t0 = time.perf_counter()
    res = simulate(built.plant, c, **built.simulate_kwargs)
    t_sim = time.perf_counter() - t0
    return [
        Figure(
            "control",
            "closed-loop RK4 step, 5-DOF Table 6 adaptive (10 parameters), compiled",
            t_circle / n_circle * 1e6,
            "us",
            "<= 2 us",
        ),
        Figure(
            "control",
            "closed-loop RK4 step, 6-DOF bandara adaptive (37 parameters), compiled",
            t6 / n6 * 1e6,
            "us",
            "",
            "Slotine-Li regressor with Coriolis and restoring terms",
        ),
        Figure(
            "control",
            "630 s circle at dt = 0.01 s, compiled loop after warm-up",
            t_circle,
            "s",
            "< 0.2 s",
            f"{n_circle} steps",
        ),
        Figure(
            "control",
            "630 s circle at dt = 0.01 s through simulate()",
            t_sim,
            "s",
            "",
            f"status {res.status}; includes storage and the result object",
        ),
    ]
