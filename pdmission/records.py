"""The plain data that passes between layers: IK answers, trajectories, energy parts, checks and the
results a run makes and a report reads (per target, per method × surface, per mission), and how a length is told.

The bottom floor of the house: it imports nothing of pdmission's, and every layer may import it.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np


@dataclass(frozen=True)
class EnergyParts:
    """One move's energy in the parts its model names, joules."""

    names: tuple[str, ...]
    values: tuple[float, ...]

    @classmethod
    def of(cls, names: tuple[str, ...], values: np.ndarray) -> EnergyParts:
        return cls(tuple(names), tuple(float(v) for v in values))

    @property
    def total(self) -> float:
        return float(sum(self.values))

    def __add__(self, other: EnergyParts) -> EnergyParts:
        if not other.names:
            return self
        if not self.names:
            return other
        if self.names != other.names:
            raise ValueError(f"cannot add energies of parts {self.names} and {other.names}")
        return EnergyParts(self.names, tuple(a + b for a, b in zip(self.values, other.values)))

    def as_dict(self) -> dict[str, float]:
        return {**dict(zip(self.names, self.values)), "total": self.total}


ZERO = EnergyParts((), ())
"""No energy, of no model: the start of a sum."""


def length(mm: float) -> str:
    """A length with the unit that shows it with digits, chosen for this one value: a table's cells each carry
    their own, so that one error of 50 mm does not print every nanometre error beside it as 0.000."""
    size = abs(mm)
    if size == 0:
        return "0 mm"
    if size >= 1.0:
        return f"{mm:.3f} mm"
    if size >= 1e-3:
        return f"{mm * 1e3:.3f} µm"
    if size >= 1e-6:
        return f"{mm * 1e6:.3f} nm"
    return f"{mm * 1e6:.3g} nm"  # three significant digits however small: never 0.000


Accept = Callable[[np.ndarray], np.ndarray]
"""Which joint vectors (N, n) a mission can use: (N,) bool."""


@dataclass
class Branches:
    """The exact IK answers offered for B targets, K per target (a closed form's branches)."""

    q: np.ndarray
    """(B, K, n) joint vectors, radians: inside the joint limits where ``feasible``, NaN where a branch does not exist."""
    feasible: np.ndarray
    """(B, K) whether the answer reaches its goal within the solver's tolerance, inside the limits."""


@dataclass
class IKResult:
    """The answer for a batch of B targets; ``q`` is always finite and inside the joint limits."""

    q: np.ndarray
    """(B, n) joint vectors, radians."""
    success: np.ndarray
    """(B,) whether the residual is within the solver's tolerance."""
    residual: np.ndarray
    """(B,) distance from the reached point to the target, mm."""
    iterations: np.ndarray
    """(B,) iterations spent over all searches."""
    searches: np.ndarray
    """(B,) searches started (1 = the seed pose was enough)."""
    reason: list[str] = field(default_factory=list)
    """(B,) 'converged', or why not."""
    branches: Branches | None = None
    """Every exact answer the solver found per target, for a pipeline that picks among them by a rule."""

    def __len__(self) -> int:
        return len(self.success)


@dataclass
class Trajectory:
    """A sampled joint-space trajectory through K waypoints, as a planner returns it (the core checks it)."""

    times: np.ndarray
    """(S,) seconds."""
    q: np.ndarray
    """(S, n) joint vectors, radians."""
    knots: np.ndarray
    """(K,) indices into the samples where each waypoint is reached."""
    path_length: np.ndarray
    """(K-1,) tool-point path length of each move, mm."""
    qd: np.ndarray | None = None
    """(S, n) joint velocities at the samples, rad/s, where the planner knows them."""
    qdd: np.ndarray | None = None
    """(S, n) joint accelerations at the samples, rad/s²."""
    breakpoint_jump: float | None = None
    """The planner's own measure of C2, where it is built of polynomial pieces: the largest relative jump of
    position, velocity or acceleration across their breakpoints."""
    breakpoints_c2: bool = True
    """Whether that jump is within the planner's own tolerance."""


CONTACT_STAGES = ("approach", "dwell", "retreat")
"""The stages of a target in which the sensor may touch the surface (docs/safety.md#contact-stages)."""

PAPER_TOLERANCE_MM = 15.0
"""Section 4.5: the paper applies the gap tolerance to every target."""

MISSION_REGION_MARGIN_MM = 50.0
"""How far the ``mission`` region (where a learned solver trains and ``compare`` draws) reaches beyond the box
of the mission's targets in their stations' base frames, on every side (docs/learned.md)."""


@dataclass(frozen=True)
class TargetResult:
    """One target: where it is, the joints the pipeline chose, where the tool went, and the move's cost."""

    method: str
    surface: str
    feature: str
    kind: str
    point: int
    """Which point of its feature it is, from 1 (the reports' ``#1``)."""
    target_mm: tuple[float, float, float]
    target_base_mm: tuple[float, float, float]
    joints_deg: tuple[float, ...]
    reached_base_mm: tuple[float, float, float]
    error_mm: float
    energy: EnergyParts
    path_mm: float
    duration_s: float
    tolerance_mm: float
    solver_reason: str
    axis_error_deg: float = 0.0
    """Angle between the tool axis and the surface's inward normal (informative for a free approach)."""
    axis_tolerance_deg: float | None = None
    """The method's axis tolerance for a normal approach; None for a free one."""
    approach: str = "free"
    branch: str = ""
    """The IK configuration the pipeline chose, e.g. 'shoulder-front/elbow-up/wrist-noflip'; '' if unnamed."""
    collision: str = ""
    """'' when the pose and the move into it keep the clearance margin, else what comes too close to what."""
    clearance_mm: float = float("inf")
    """The smallest distance from any link or sensor body to any obstacle over the pose and the move into it
    (the contact patch excepted), mm; negative: they overlap."""
    station: int = 1
    """Which of the surface's stations serves it, in the mission file's order, from 1 (as the reports)."""
    slow_move: str = ""
    """'' unless the move's duration is set by a joint that hardly moves the tool (:mod:`pdmission.planner.slow_moves`)."""
    approach_error_mm: float | None = None
    """How far the pre-contact pose misses its point ``approach_distance`` out, mm; None without an approach."""
    approach_straightness_mm: float | None = None
    """How far the tool point strays from the approach's straight line, mm; None without an approach."""
    contact_gap_mm: float | None = None
    """The smallest distance between the sensor's body and the cabinet during the target's contact stages, mm
    (0: touching; negative: inside it); None where it has none."""
    stretched: str = ""
    """'' unless the timing made the move into it longer than the paper's to keep the arm's speed and
    acceleration limits: which joint needs how long, and which limit (:func:`pdmission.planner.timing.respect_limits`)."""

    @property
    def within_position_tolerance(self) -> bool:
        return self.error_mm <= self.tolerance_mm

    @property
    def within_approach_tolerance(self) -> bool:
        """The pre-contact pose, checked like the target itself: within the same tolerance."""
        return self.approach_error_mm is None or self.approach_error_mm <= self.tolerance_mm

    @property
    def within_axis_tolerance(self) -> bool:
        return self.axis_tolerance_deg is None or self.axis_error_deg <= self.axis_tolerance_deg

    @property
    def within_tolerance(self) -> bool:
        """Position within the feature's tolerance (and the pre-contact pose too, with an approach) and, for a
        normal approach, the axis within the method's."""
        return self.within_position_tolerance and self.within_axis_tolerance and self.within_approach_tolerance

    @property
    def within_paper_tolerance(self) -> bool:
        return self.error_mm <= PAPER_TOLERANCE_MM


@dataclass(frozen=True)
class TrajectoryCheck:
    """What a trajectory planner measured on its samples."""

    duration_s: float
    path_mm: float
    within_limits: bool
    limit_violations: list[str]
    """One line per joint that leaves a limit it is checked against (``checked``): by how much and when."""
    c2: bool
    """Whether position, velocity and acceleration are continuous at every breakpoint."""
    c2_jump: float
    """Largest relative jump of position, velocity or acceleration across a breakpoint."""
    max_speed_deg_s: float
    max_acceleration_deg_s2: float
    c1: bool = True
    """Whether position and velocity are continuous at every waypoint."""
    timing: str = "paper"
    """'paper': the paper's synchronised durations, each move too fast for the arm's limits stretched, C2 required;
    'topp': time-optimal, bang-bang in acceleration, so C1 is required."""
    checked: tuple[str, ...] = ("position",)
    """The joint limits ``within_limits`` covers, on the samples: 'position', and 'speed' and 'acceleration'
    where the arm declares them (``max_speed``, ``max_acceleration``)."""

    @property
    def ok(self) -> bool:
        return self.within_limits and (self.c2 if self.timing == "paper" else self.c1)


@dataclass(frozen=True)
class TourMotion:
    """A tour's planned joint motion, base frame: the samples the trajectory planner made (and the timing
    gave them), the stops and which stops touch the targets. What a viewer draws and an export resamples."""

    times: np.ndarray
    """(S,) seconds from the start of the tour."""
    q: np.ndarray
    """(S, n) joint vectors, radians."""
    qd: np.ndarray | None
    """(S, n) joint velocities, rad/s, where the planner knows them."""
    qdd: np.ndarray | None
    """(S, n) joint accelerations, rad/s²."""
    knots: np.ndarray
    """(K,) sample index of each stop (home, pre-contact, contact, dwell and via poses, home)."""
    touches: tuple[int, ...]
    """The stop index at which each target, in visit order, is touched."""
    timing: str = "paper"
    """How the samples are timed: 'paper' (synchronised durations) or 'topp' (time-optimal)."""
    stages: tuple[StageSpan, ...] = ()
    """The tour's stages in order, covering it from its first sample to its last."""


@dataclass(frozen=True)
class StageSpan:
    """One stage of a tour: what the arm does between two samples (docs/safety.md#contact-stages)."""

    stage: str
    """'transit', 'approach', 'dwell' or 'retreat'."""
    target: int | None
    """The target whose stage it is, by its place in the tour's visit order, from 1; None for the transits."""
    start: int
    end: int
    """Sample indices of its first and last sample."""


@dataclass(frozen=True)
class BasePath:
    """The base's planned travel into a station (:mod:`pdmission.planner.travel`), cabinet frame."""

    poses: tuple[tuple[float, float, float], ...]
    """Where it stops: x, y (mm) and heading (degrees), from the station before to this one; between two of
    equal position it turns in place, between two of equal heading it drives straight."""
    length_mm: float
    """How far the base axis travels."""
    clearance_mm: float
    """The smallest distance along it from the chassis or the stowed arm to any obstacle."""


@dataclass(frozen=True)
class TourPass:
    """What the tour pass (:mod:`pdmission.planner.tour_refine`) did to one station's tour under ``objective: tour``."""

    unrefined_energy_j: float
    """The tour's energy before the pass (its return included), priced as the report prices it, J."""
    taken: int
    """Targets whose refined pose the pass kept (the tour cost less with it)."""
    refused: int
    """Targets that kept their pose before the pass: the refined one was dearer in the tour, or missed."""


@dataclass(frozen=True)
class StationRun:
    """One station of a surface: where the base stands, and the move back home before it leaves."""

    x: float
    y: float
    z: float
    heading: float
    """mm (cabinet frame) and degrees: the base's origin, its height and the heading of its x axis."""
    targets: int
    """How many of the run's targets it serves."""
    return_energy: EnergyParts
    return_path_mm: float
    return_collision: str = ""
    """'' when the move back home keeps the clearance margin."""
    return_clearance_mm: float = float("inf")
    return_slow_move: str = ""
    return_stretched: str = ""
    """'' unless the timing made the move back home longer than the paper's (as :attr:`TargetResult.stretched`)."""
    motion: TourMotion | None = field(default=None, compare=False, repr=False)
    """This station's tour's planned joint motion (in its own base frame)."""
    base_path: BasePath | None = None
    """The base's travel into this station from the one before it in run order; None into the first."""
    travel_failure: str = ""
    """'' unless no clear travel into this station was found: then why."""
    footprint_mm: tuple[tuple[float, float], ...] = ()
    """The chassis' corners at this station, x and y (mm, cabinet frame), for the figures."""
    index: int = 1
    """Which of the surface's stations it is, in the mission file's order, from 1 (as the reports)."""
    tour_pass: TourPass | None = None
    """The tour pass's record under a refiner's ``objective: tour``; None without one."""


@dataclass(frozen=True)
class SurfaceRun:
    """One method on one surface: its targets in visit order, station by station, the return moves apart."""

    method: str
    surface: str
    station: tuple[float, float, float]
    """The first base station: x, y (mm, cabinet frame) and heading (degrees)."""
    targets: list[TargetResult]
    stations: list[StationRun]
    trajectory: TrajectoryCheck
    travel_m: float = 0.0
    """How far the base travels into the run's stations (each from the station before it in run order, the
    previous run's included), along the planned paths, metres."""
    travel_energy_per_metre: float | None = None
    """J per metre of that travel; None leaves it unpriced."""
    tool_path_mm: tuple[tuple[float, float, float], ...] = ()
    """The tool point along the planned trajectory, cabinet frame (for Figure 20)."""
    motion: TourMotion | None = field(default=None, compare=False, repr=False)
    """The first station's planned joint motion, for the viewer and the export (each station's is on its
    :class:`StationRun`); None where a result was made without it."""
    arm_capsules_mm: tuple[tuple[tuple[float, ...], ...], ...] = ()
    """Per target, the arm's capsules at its pose, cabinet frame: rows (ax, ay, az, bx, by, bz, radius) (Figure 20)."""

    @property
    def return_energy(self) -> EnergyParts:
        """Every station's move back home, summed."""
        return sum((s.return_energy for s in self.stations), ZERO)

    @property
    def return_path_mm(self) -> float:
        return sum(s.return_path_mm for s in self.stations)

    @property
    def return_collision(self) -> str:
        return "; ".join(s.return_collision for s in self.stations if s.return_collision)

    @property
    def return_clearance_mm(self) -> float:
        return min(s.return_clearance_mm for s in self.stations)

    @property
    def return_slow_move(self) -> str:
        return "; ".join(s.return_slow_move for s in self.stations if s.return_slow_move)

    @property
    def clearance_mm(self) -> float:
        """The smallest clearance of every pose and move of the run, the returns included."""
        return min([t.clearance_mm for t in self.targets] + [self.return_clearance_mm])

    @property
    def travel_energy_j(self) -> float | None:
        return None if self.travel_energy_per_metre is None else self.travel_m * self.travel_energy_per_metre

    @property
    def avg_error_mm(self) -> float:
        return sum(t.error_mm for t in self.targets) / len(self.targets)

    @property
    def energy(self) -> EnergyParts:
        """Energy of the moves into the targets; the return moves are apart, as in Table 12."""
        return sum((t.energy for t in self.targets), ZERO)

    @property
    def max_axis_error_deg(self) -> float:
        return max(t.axis_error_deg for t in self.targets)

    @property
    def failures(self) -> int:
        return sum(not t.within_tolerance for t in self.targets)

    def _station(self, number: int) -> str:
        return f" from station {number}" if len(self.stations) > 1 else ""

    @property
    def collisions(self) -> list[str]:
        """Every move of this run that comes closer than the margin, the returns included: what and where."""
        named = [
            f"{t.feature} #{t.point}: {t.collision} (its pose or the move into it{self._station(t.station)})"
            for t in self.targets
            if t.collision
        ]
        returns = [
            f"return move{self._station(s.index)}: {s.return_collision}" for s in self.stations if s.return_collision
        ]
        return named + returns + self.travel_failures

    @property
    def travel_failures(self) -> list[str]:
        """Every travel into this run's stations that no clear path was found for: where, and why."""
        stations = enumerate(self.stations)
        return [f"travel into station {k + 1}: {s.travel_failure}" for k, s in stations if s.travel_failure]

    @property
    def slow_moves(self) -> list[str]:
        """Every move of this run whose duration a joint sets that hardly moves the tool, the returns included."""
        named = [f"{t.feature} #{t.point}: {t.slow_move}" for t in self.targets if t.slow_move]
        returns = [
            f"return move{self._station(s.index)}: {s.return_slow_move}" for s in self.stations if s.return_slow_move
        ]
        return named + returns

    @property
    def stretched_moves(self) -> list[str]:
        """Every move of this run the timing made longer than the paper's to keep the arm's limits, returns included."""
        named = [f"{t.feature} #{t.point}: {t.stretched}" for t in self.targets if t.stretched]
        returns = [f"return move{self._station(s.index)}: {s.return_stretched}" for s in self.stations]
        return named + [line for line, s in zip(returns, self.stations) if s.return_stretched]


@dataclass(frozen=True)
class MissionResult:
    """A planned mission: every method × surface run, and what produced it."""

    mission: str
    cabinet: str
    arm: str
    pipeline: list[str]
    energy_model: str
    seed: int
    runs: list[SurfaceRun] = field(default_factory=list)
    branch_rule: str = "motion"
    """How the pipeline picked among an IK solver's exact branches (see :mod:`pdmission.planner.branches`)."""
    collisions: str = "report"
    """How the report labels a move that comes too close: 'fail' (FAIL lines) or 'report' (HITS lines); either way
    the plan is not ok."""
    energy_parts: tuple[str, ...] = ()
    """The parts the energy model names, e.g. ('rot', 'pot', 'trans', 'fric')."""
    timing: str = "paper"
    """How the moves were timed, and so costed: 'paper' (synchronised durations) or 'topp' (time-optimal)."""
    plugins: dict[str, dict[str, str]] = field(default_factory=dict)
    """Per table (methods, solvers, energy_models), each name used → 'distribution version' that supplied it."""
    warnings: list[str] = field(default_factory=list)
    """What the plan left out that a user may not expect, one line each (a feature no method inspects)."""
    beside_paper: bool = False
    """Whether the report shows the paper's Table 12 figures beside ours."""
    objective: str = ""
    """What the pipeline's refiners priced: 'tour' (a refiner's ``objective: tour``: the tour pass ran), 'move'
    (each move into a target alone, the paper's), '' with no refiner."""
    energy_sources: dict[str, str] = field(default_factory=dict)
    """Where each energy constant came from (mean_speed, arm_mass, the model's own): 'mission', the URDF's data, or
    the paper's defaults (:func:`pdmission.model.arm_energy.energy_sources`)."""
    sensor_bodies: dict[str, dict[str, Any]] = field(default_factory=dict)
    """Per method, the sensor body its collision checks saw: {'shape': 'box', 'size_mm': [w, h, depth]} or
    {'shape': 'cylinder', 'radius_mm': r, 'length_mm': depth} (the allowance included), or {} for none."""

    @property
    def targets(self) -> list[TargetResult]:
        return [t for run in self.runs for t in run.targets]

    @property
    def faces_surfaces(self) -> bool:
        """Whether any target has a normal approach, so that its axis error is checked."""
        return any(t.axis_tolerance_deg is not None for t in self.targets)

    @property
    def methods(self) -> list[str]:
        return list(dict.fromkeys(run.method for run in self.runs))

    @property
    def surfaces(self) -> list[str]:
        return list(dict.fromkeys(run.surface for run in self.runs))

    def runs_of(self, method: str) -> list[SurfaceRun]:
        return [run for run in self.runs if run.method == method]

    def method_avg_error_mm(self, method: str) -> float:
        errors = [t.error_mm for run in self.runs_of(method) for t in run.targets]
        return sum(errors) / len(errors)

    def method_energy(self, method: str) -> EnergyParts:
        return sum((run.energy for run in self.runs_of(method)), ZERO)

    @property
    def ok(self) -> bool:
        """Every target within tolerance, every trajectory within limits and C2, and every move clear: a plan a
        robot can run. ``collisions: report`` lists the hits as HITS rather than FAIL; it never makes them pass."""
        clear = not any(run.collisions for run in self.runs)
        return all(t.within_tolerance for t in self.targets) and all(run.trajectory.ok for run in self.runs) and clear


@dataclass(frozen=True)
class CabinetPlan:
    """One cabinet of a line-up: where it stands and its planned mission, or why planning it failed."""

    name: str
    type: str
    position_mm: float
    result: MissionResult | None
    error: str = ""
    """'' when planned, else the reason its planning raised."""


@dataclass(frozen=True)
class LineupResult:
    """A planned line-up: every cabinet in the robot's path order, and the base's travel along the row."""

    lineup: str
    cabinets: list[CabinetPlan]
    travel_m: float
    travel_energy_per_metre: float | None = None
    """J per metre of base travel; None leaves the travel unpriced."""

    @property
    def planned(self) -> list[MissionResult]:
        return [c.result for c in self.cabinets if c.result is not None]

    @property
    def targets(self) -> int:
        return sum(len(r.targets) for r in self.planned)

    @property
    def failures(self) -> int:
        """Targets outside their tolerance, over every planned cabinet."""
        return sum(not t.within_tolerance for r in self.planned for t in r.targets)

    @property
    def energy_j(self) -> float:
        """The sum of the cabinets' Table 12 totals (return moves apart, as there)."""
        return sum(run.energy.total for r in self.planned for run in r.runs)

    @property
    def return_energy_j(self) -> float:
        return sum(run.return_energy.total for r in self.planned for run in r.runs)

    @property
    def travel_energy_j(self) -> float | None:
        return None if self.travel_energy_per_metre is None else self.travel_m * self.travel_energy_per_metre

    @property
    def total_energy_j(self) -> float:
        """Moves into the targets, return moves and the base's travel (where priced): the whole line-up."""
        return self.energy_j + self.return_energy_j + (self.travel_energy_j or 0.0)

    @property
    def ok(self) -> bool:
        """Every cabinet planned, and each one ok by its own mission's rules."""
        return all(c.result is not None and c.result.ok for c in self.cabinets)
