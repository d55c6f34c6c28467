"""The paper's energy formula (Luo et al. 2025, Eq. 18–25), written once and compiled (numba).

A move turning joint i by Δθᵢ in T seconds, with m the arm's mass plus the sensor's and d the tool's path:
E_rot = Σ ½ Iᵢ (Δθᵢ / T)², E_pot = m g |Δh|, E_trans = ½ m (d / T)², E_fric = k m g d. The ``paper`` energy
model prices its moves with :func:`move_parts`; the refiners' compiled searches price a candidate with
:func:`line_energy`, from the model's closed form (:meth:`~pdmission.EnergyModel.line_form`: the moments
of inertia, the mean joint speeds, then m, g and k) and the candidate's tool rise and path, or several
candidates side by side with :func:`line_energy_columns`.
"""

from __future__ import annotations

import numpy as np
from numba import njit

MM = 1e-3
"""Metres per millimetre."""


@njit(cache=True, nogil=True)
def paper_parts(
    inertia: np.ndarray, mass: float, g: float, friction: float, q_a: np.ndarray, q_b: np.ndarray, duration: float,
    rise_mm: float, path_mm: float,
) -> tuple[float, float, float, float]:  # fmt: skip
    """(rot, pot, trans, fric) J of one move q_a → q_b (n,) rad in ``duration`` s, its tool rise and path in
    mm. A move of no duration has no translational part, and its joints' travel counts as made in 1 s."""
    rot = 0.0
    for i in range(q_a.shape[0]):
        rot += _joint_part(inertia[i], q_a[i], q_b[i], duration)
    pot, trans, fric = _tool_parts(mass, g, friction, duration, rise_mm, path_mm)
    return 0.5 * rot, pot, trans, fric


@njit(cache=True, nogil=True, inline="always")
def _joint_part(inertia: float, a: float, b: float, duration: float) -> float:
    """2 E_rot of one joint turning a → b in ``duration`` s (in 1 s where the move has no duration)."""
    omega = abs(b - a) / (duration if duration > 0.0 else 1.0)
    return inertia * omega * omega


@njit(cache=True, nogil=True, inline="always")
def _tool_parts(
    mass: float, g: float, friction: float, duration: float, rise_mm: float, path_mm: float
) -> tuple[float, float, float]:
    """(pot, trans, fric) J of a move of ``duration`` s whose tool rises ``rise_mm`` along a path of ``path_mm``."""
    path = path_mm * MM
    pot = mass * g * abs(rise_mm) * MM
    fric = friction * mass * g * path
    moving = duration > 0.0
    safe = duration if moving else 1.0
    return pot, 0.5 * mass * (path / safe) ** 2 if moving else 0.0, fric


@njit(cache=True, nogil=True)
def line_duration(speed: np.ndarray, start: np.ndarray, q: np.ndarray) -> float:
    """s a straight move start → q takes at the mean joint speeds: its slowest joint's travel over its speed."""
    duration = 0.0
    for i in range(start.shape[0]):
        duration = max(duration, abs(q[i] - start[i]) / speed[i])
    return duration


@njit(cache=True, nogil=True)
def line_energy(form: np.ndarray, start: np.ndarray, q: np.ndarray, rise_mm: float, path_mm: float) -> float:
    """J of the straight move start → q (n,) with tool rise and path ``rise_mm``, ``path_mm``, priced by the
    closed form ``form`` (:meth:`~pdmission.EnergyModel.line_form`) at the mean joint speeds."""
    n = start.shape[0]
    duration = line_duration(form[n : 2 * n], start, q)
    rot, pot, trans, fric = paper_parts(
        form[:n], form[2 * n], form[2 * n + 1], form[2 * n + 2], start, q, duration, rise_mm, path_mm
    )
    return pot + fric + (rot + trans)


@njit(cache=True, nogil=True)
def line_energy_columns(
    form: np.ndarray, start: np.ndarray, q: np.ndarray, rise_mm: np.ndarray, path_mm: np.ndarray, count: int,
    out: np.ndarray, duration: np.ndarray,
) -> None:  # fmt: skip
    """``out[c]`` = :func:`line_energy` of the straight move start → ``q[:, c]`` (n, ≥ count) with tool rise and
    path ``rise_mm[c]``, ``path_mm[c]``, bit for bit, for c < count: the moves side by side (SIMD), ``duration``
    (≥ count) scratch."""
    n = start.shape[0]
    for c in range(count):
        duration[c], out[c] = 0.0, 0.0
    for i in range(n):
        speed = form[n + i]
        for c in range(count):
            duration[c] = max(duration[c], abs(q[i, c] - start[i]) / speed)
    for i in range(n):
        inertia = form[i]
        for c in range(count):
            out[c] += _joint_part(inertia, start[i], q[i, c], duration[c])
    mass, g, friction = form[2 * n], form[2 * n + 1], form[2 * n + 2]
    for c in range(count):
        pot, trans, fric = _tool_parts(mass, g, friction, duration[c], rise_mm[c], path_mm[c])
        out[c] = pot + fric + (0.5 * out[c] + trans)


@njit(cache=True, nogil=True)
def line_energies(form: np.ndarray, q_a: np.ndarray, q_b: np.ndarray, rise_mm: np.ndarray, path_mm: np.ndarray) -> np.ndarray:
    """(M,) :func:`line_energy` of M straight moves q_a → q_b (M, n)."""
    out = np.empty(q_a.shape[0])
    for k in range(q_a.shape[0]):
        out[k] = line_energy(form, q_a[k], q_b[k], rise_mm[k], path_mm[k])
    return out


@njit(cache=True, nogil=True)
def move_parts(
    inertia: np.ndarray, mass: float, g: float, friction: float, q_a: np.ndarray, q_b: np.ndarray,
    duration: np.ndarray, rise_mm: np.ndarray, path_mm: np.ndarray,
) -> np.ndarray:  # fmt: skip
    """(M, 4) :func:`paper_parts` of M moves q_a → q_b (M, n) with ``duration``, ``rise_mm``, ``path_mm`` (M,)."""
    out = np.empty((q_a.shape[0], 4))
    for k in range(q_a.shape[0]):
        out[k, 0], out[k, 1], out[k, 2], out[k, 3] = paper_parts(
            inertia, mass, g, friction, q_a[k], q_b[k], duration[k], rise_mm[k], path_mm[k]
        )
    return out
