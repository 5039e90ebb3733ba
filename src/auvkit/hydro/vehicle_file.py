"""Writing hydro results into vehicle files: update a section, validate, write atomically."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from auvkit.errors import VehicleFileError
from auvkit.hydro.damping import DOFS, DampingFit
from auvkit.hydro.mass import MassProperties
from auvkit.model.config import VehicleConfig
from auvkit.model.loader import load_vehicle_config, parse_vehicle_config, save_vehicle_config

__all__ = ["update_vehicle_file", "with_added_mass", "with_damping", "with_mass_properties"]


def _set_diag(values: list[Any], entries: Mapping[int, float]) -> list[Any]:
    arr = np.asarray(values, dtype=float)
    if arr.shape == (6,):
        for i, x in entries.items():
            arr[i] = x
        return arr.tolist()
    arr = arr.copy()
    for i, x in entries.items():
        arr[i, i] = x
    return arr.tolist()


def with_damping(data: dict[str, Any], fits: Mapping[str, DampingFit]) -> dict[str, Any]:
    """Vehicle mapping with the fitted DOFs' D_l (b) and D_q (a) diagonal entries replaced."""
    out = dict(data)
    damp = dict(out.get("damping", {"linear": [0.0] * 6, "quadratic": [0.0] * 6}))
    damp["linear"] = _set_diag(damp["linear"], {DOFS.index(d): f.b for d, f in fits.items()})
    damp["quadratic"] = _set_diag(damp["quadratic"], {DOFS.index(d): f.a for d, f in fits.items()})
    out["damping"] = damp
    return out


def with_quadratic_damping(data: dict[str, Any], quadratic: np.ndarray) -> dict[str, Any]:
    """Vehicle mapping with the D_q diagonal replaced by ``quadratic`` (6 values)."""
    out = dict(data)
    damp = dict(out.get("damping", {"linear": [0.0] * 6, "quadratic": [0.0] * 6}))
    damp["quadratic"] = _set_diag(damp["quadratic"], {i: float(x) for i, x in enumerate(quadratic)})
    out["damping"] = damp
    return out


def with_mass_properties(
    data: dict[str, Any], props: MassProperties, *, neutral: bool = True
) -> dict[str, Any]:
    """Vehicle mapping with the rigid body from ``props``, the body origin moved to the CG.

    With ``neutral`` the buoyancy equals the weight (paper Sec. 2, W ~ B); otherwise the displaced
    volume of ``props`` sets it.
    """
    out = dict(data)
    rb: dict[str, Any] = {
        "mass": props.mass,
        "center_of_gravity": [0.0, 0.0, 0.0],
        "center_of_buoyancy": (props.center_of_buoyancy - props.center_of_gravity).tolist(),
        "inertia": props.inertia.tolist(),
    }
    if not neutral:
        rb["displaced_volume"] = props.volume
    out["rigid_body"] = rb
    return out


def with_added_mass(data: dict[str, Any], matrix: np.ndarray) -> dict[str, Any]:
    """Vehicle mapping with the 6x6 added-mass matrix (symmetric part) written in."""
    out = dict(data)
    am = dict(out.get("added_mass", {}))
    am["matrix"] = np.asarray(matrix, dtype=float).tolist()
    am.setdefault("symmetrize", True)
    am.setdefault("diagonal_only", False)
    out["added_mass"] = am
    return out


def update_vehicle_file(dest: str | Path, base: str | Path | None, update: Any) -> tuple[Path, VehicleConfig]:
    """Apply ``update(mapping) -> mapping`` to a vehicle file and write ``dest`` atomically.

    ``base`` is a shipped name or a path (default: ``dest`` itself, which must then exist). The
    result is validated before anything is written; an invalid result raises
    :class:`VehicleFileError` and leaves ``dest`` untouched.
    """
    src = base if base is not None else dest
    if base is None and not Path(dest).exists():
        raise VehicleFileError(f"{dest}: no such vehicle file to update (give a base vehicle, e.g. bandara)")
    cfg = load_vehicle_config(src)
    data = update(cfg.model_dump(exclude_none=True))
    new = parse_vehicle_config(data, f"{dest} (updated)")
    return save_vehicle_config(new, dest), new
