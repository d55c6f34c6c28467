"""Energy constants from the arm's own data, for an arm that is not the paper's: a URDF's ``<inertial>``s
(``Arm.inertials``) and velocity limits (``Arm.max_speed``) stand in for the paper's Table 7 values, so that a URDF
arm plans with no hand-typed energy block; a mission's own values still win.

- ``energy.mean_speed``: each joint's speed limit ÷ 2.25, so that the rest-to-rest profile's peak (2.25 × the mean,
  :func:`pdmission.energy.motion_profile.profile_peaks`) reaches the limit and never passes it;
- ``energy.arm_mass``: the moving links' masses (every body a joint turns; the base stands still);
- the ``paper`` model's moments of inertia: :func:`joint_inertia`, each joint's moment about its own axis at the
  home pose of everything it turns.

Where each value came from is kept (:func:`energy_sources`) for the report.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .arm import Arm

MISSION, PAPER = "mission", "paper Table 7"
PROFILE_PEAK_SPEED = 2.25
"""The rest-to-rest profile's speed peak over its mean (:func:`pdmission.energy.motion_profile.profile_peaks`, a
layer above this one; a test checks they agree)."""


def origin(arm: Arm, what: str) -> str:
    """How a source reads: 'URDF inertials', or 'arm.inertials' for an arm typed as DH rows."""
    if arm.urdf:
        return f"URDF {what}"
    return {"inertials": "arm.inertials", "velocity limits": "arm.max_speed"}[what]


def derived_energy(arm: Arm) -> dict[str, tuple[Any, str]]:
    """The energy section's per-arm values the arm's own data give: name → (value, where it came from)."""
    out: dict[str, tuple[Any, str]] = {}
    if arm.max_speed is not None:
        speeds = [float(v) for v in np.radians(arm.max_speed) / PROFILE_PEAK_SPEED]
        out["mean_speed"] = (speeds, f"{origin(arm, 'velocity limits')} ÷ {PROFILE_PEAK_SPEED:g}")
    if arm.inertials is not None:
        out["arm_mass"] = (float(sum(link.mass for link in arm.inertials)), origin(arm, "inertials"))
    return out


def joint_inertia(arm: Arm) -> np.ndarray:
    """(n,) kg·m²: each joint's moment of inertia about its own axis at the home pose, of every body it turns (their
    inertias about their centres of mass and their masses' distances from the axis); needs ``arm.inertials``."""
    if arm.inertials is None:
        raise ValueError(f"arm '{arm.name}' gives no inertials")
    frames = arm.frames(arm.home_rad)
    out = np.zeros(arm.n_joints)
    for j, link in enumerate(arm.inertials):
        turn, place = frames[j + 1, :3, :3], frames[j + 1, :3, 3]
        centre = (place + turn @ np.asarray(link.com)) * 1e-3  # metres, base frame
        inertia = turn @ np.asarray(link.inertia) @ turn.T
        for i in range(j + 1):  # joint i turns body j
            axis, through = frames[i, :3, 2], frames[i, :3, 3] * 1e-3
            arm_length = np.linalg.norm(np.cross(centre - through, axis))
            out[i] += axis @ inertia @ axis + link.mass * arm_length**2
    return out


def energy_sources(mission: Any, model: Any) -> dict[str, str]:
    """Where each energy constant of the plan came from: the mission's ``energy`` values, the arm's own data, or
    the paper's defaults; and the model's own (its ``sources``, if it keeps them)."""
    derived = getattr(mission.energy, "derived", {})
    given = mission.energy.model_fields_set
    out = {
        name: MISSION if name in given and name not in derived else derived.get(name, PAPER)
        for name in ("mean_speed", "arm_mass")
    }
    return {**out, **getattr(model, "sources", {})}
