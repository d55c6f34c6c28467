"""MissionReplay → text: a line per tour and the totals (a plain table), or JSON (docs/replay.md)."""

from __future__ import annotations

import json
import math
from dataclasses import asdict
from typing import Any

from ..studies.replay import MissionReplay, TourReplay

FORMATS = ("table", "json")


def _mm(value: float) -> str:
    return "—" if not math.isfinite(value) else f"{value:.2f}"


def _nearest(tour: TourReplay, contact: bool) -> float:
    return min((s.nearest_mm for s in tour.stages if (s.stage != "transit") == contact), default=math.inf)


def _torque(tour: TourReplay) -> str:
    """The joint nearest its effort limit (or with the largest torque, without limits): 'j2 4409 N·m (29%)'."""
    tracking = tour.tracking
    if tracking is None:
        return "—"
    ratios = [t / e if e else None for t, e in zip(tracking.peak_torque_nm, tracking.effort_nm)]
    if any(r is not None for r in ratios):
        j = max((i for i, r in enumerate(ratios) if r is not None), key=lambda i: ratios[i])
        return f"j{j + 1} {tracking.peak_torque_nm[j]:.0f} N·m ({100 * ratios[j]:.0f}%)"
    j = max(range(len(tracking.peak_torque_nm)), key=lambda i: tracking.peak_torque_nm[i])
    return f"j{j + 1} {tracking.peak_torque_nm[j]:.0f} N·m"


HEADER = ("tour", "s", "contacts (ms)", "dwells", "gap mm", "transit mm", "stages mm", "track °", "peak torque", "")


def tour_row(tour: TourReplay) -> tuple[str, ...]:
    """One tour's figures: where, how long, the steps in contact outside / inside the contact stages, the dwells
    touched, the housing's smallest gap to the cabinet, the nearest distances, tracking and torque, and a verdict."""
    outside = next(s.contact_steps for s in tour.stages if s.stage == "transit")
    inside = sum(s.contact_steps for s in tour.stages if s.stage != "transit")
    tracking = "—" if tour.tracking is None else f"{tour.tracking.error_deg:.3f}"
    verdict = "ok" if tour.ok else "FAIL"
    return (
        f"{tour.method} {tour.surface} #{tour.station}", f"{tour.duration_s:.2f}", f"{outside} / {inside}",
        f"{tour.touched}/{tour.targets}", _mm(tour.gap_mm), _mm(_nearest(tour, False)), _mm(_nearest(tour, True)),
        tracking, _torque(tour), verdict,
    )  # fmt: skip


def totals(replay: MissionReplay) -> list[str]:
    """The lines under the table: what was replayed, the verdict's reasons, the torques against the limits."""
    tours = replay.tours
    steps = sum(t.steps for t in tours)
    flagged = sum(t.flagged_steps for t in tours)
    lines = [
        f"{len(tours)} tours, {steps} steps at {replay.rate_hz:g} Hz ({steps / replay.rate_hz:.1f} s); "
        f"distances measured up to {replay.distmax_mm:g} mm (— : none nearer)",
        f"contacts outside the contact stages or not the housing on the cabinet: {flagged} steps; "
        f"dwells touched {sum(t.touched for t in tours)}/{sum(t.targets for t in tours)}; "
        f"deepest housing penetration {max((t.penetration_mm for t in tours), default=0.0):.4f} mm",
    ]
    for tour in tours:
        lines += [f"  {tour.method} {tour.surface} #{tour.station}: {flag}" for flag in tour.flags]
    tracked = [t.tracking for t in tours if t.tracking is not None]
    if tracked:
        n = len(tracked[0].peak_torque_nm)
        peaks = [max(t.peak_torque_nm[j] for t in tracked) for j in range(n)]
        efforts = tracked[0].effort_nm
        said = ", ".join(
            f"j{j + 1} {peaks[j]:.1f}" + (f"/{efforts[j]:g}" if efforts[j] is not None else "") for j in range(n)
        )
        lines.append(
            f"dynamic replay: largest tracking error {max(t.error_deg for t in tracked):.3f}°, peak torques N·m "
            f"{said}" + (" (/ the URDF's effort limit)" if any(e is not None for e in efforts) else "")
        )
        over = sorted({f"j{j + 1}" for t in tracked for j in t.over})
        if over:
            lines.append(f"over the effort limit: {', '.join(over)}")
    lines.append(replay.dynamics)
    lines.append("replay ok: no contact outside the contact stages, no penetration" if replay.ok else "replay FAILED")
    return [line for line in lines if line]


def to_table(replay: MissionReplay) -> str:
    """Plain columns, a line per tour, then the totals."""
    rows = [HEADER, *(tour_row(t) for t in replay.tours)]
    widths = [max(len(row[c]) for row in rows) for c in range(len(HEADER))]
    text = [
        "  ".join(cell.ljust(w) if c == 0 else cell.rjust(w) for c, (cell, w) in enumerate(zip(row, widths))).rstrip()
        for row in rows
    ]
    return "\n".join([f"MuJoCo replay of {replay.mission}", *text, "", *totals(replay)]) + "\n"


def _finite(value: Any) -> Any:
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: _finite(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_finite(v) for v in value]
    return value


def to_dict(replay: MissionReplay) -> dict[str, Any]:
    """The replay as plain data (infinite distances as null: nothing came within distmax)."""
    data = asdict(replay)
    data["ok"] = replay.ok
    for tour, source in zip(data["tours"], replay.tours):
        tour["ok"] = source.ok
    return _finite(data)


def render_replay(replay: MissionReplay, fmt: str = "table") -> str:
    if fmt == "json":
        return json.dumps(to_dict(replay), indent=2) + "\n"
    if fmt == "table":
        return to_table(replay)
    raise ValueError(f"unknown format {fmt!r}; choose one of {', '.join(FORMATS)}")
