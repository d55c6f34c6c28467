"""The base's travel planner (a visibility graph with turns in place) against OMPL in SE(2), on every leg of a mission.

For each pair of consecutive stations of the run order (method × surface × station) of
``missions/kyn28a-normal.yaml`` (with the chassis the tests give it, whose stations it fits), it plans the travel
with :func:`pdmission.planner.travel.plan_travel` and, as the baseline, with OMPL's RRT* in a Reeds–Shepp space
(turning radius ``--radius`` mm, the nearest OMPL state space to a tracked base that turns in place) for
``--budget`` seconds, its path simplified, every state checked by the same exact clearance (chassis and stowed arm
against every obstacle, at least the margin). It prints per leg each one's length and time, and the totals.
Command: ``python bench/bench_travel.py [--budget S] [--radius MM]`` (defaults 1 s and 50 mm).
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import numpy as np
import yaml

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))

from helpers import kyn28a_normal_data  # noqa: E402

from pdmission.model.frames import stations_for  # noqa: E402
from pdmission.model.loader import parse_mission  # noqa: E402
from pdmission.planner.pipeline import resolve_methods  # noqa: E402
from pdmission.planner.travel import _clearance, plan_travel, stowed  # noqa: E402
from pdmission.plugins import load_registry  # noqa: E402


def ompl_travel(robot, start, goal, budget: float, radius: float) -> tuple[float | None, float]:
    """RRT* in a Reeds–Shepp space for ``budget`` s, simplified: the path's length (None: none found) and the time."""
    from ompl import base as ob
    from ompl import geometric as og
    from ompl import util as ou

    ou.setLogLevel(ou.LOG_NONE)
    ou.RNG.setSeed(1)
    space = ob.ReedsSheppStateSpace(radius)
    bounds = ob.RealVectorBounds(2)
    bounds.setLow(-4000.0)
    bounds.setHigh(4000.0)
    space.setBounds(bounds)
    setup = og.SimpleSetup(space)
    margin, z = robot.mission.clearance_margin, start.z

    def valid(state) -> bool:
        pose = [(state.getX(), state.getY(), math.degrees(state.getYaw()))]
        return _clearance(robot, pose, [z])[0] >= margin

    setup.setStateValidityChecker(valid)
    setup.getSpaceInformation().setStateValidityCheckingResolution(0.001)  # 8 m × 0.001: a check every ~8 mm
    a, b = space.allocState(), space.allocState()
    for state, station in ((a, start), (b, goal)):
        state.setX(station.x)
        state.setY(station.y)
        state.setYaw(math.radians((station.heading + 180.0) % 360.0 - 180.0))  # OMPL keeps yaw in [-π, π)
    setup.setStartAndGoalStates(a, b)
    setup.setPlanner(og.RRTstar(setup.getSpaceInformation()))
    began = time.perf_counter()
    solved = setup.solve(budget)
    if not solved or not setup.haveExactSolutionPath():
        return None, time.perf_counter() - began
    setup.simplifySolution(0.5)
    return setup.getSolutionPath().length(), time.perf_counter() - began


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--budget", type=float, default=1.0)
    parser.add_argument("--radius", type=float, default=50.0)
    args = parser.parse_args()
    data = kyn28a_normal_data()
    chassis = yaml.safe_dump(data["chassis"], default_flow_style=True).strip()
    print(f"missions/kyn28a-normal.yaml with chassis {chassis}")
    mission = parse_mission(data)
    methods = resolve_methods(mission, load_registry())
    robot = stowed(mission, methods[0])
    order = [s for _ in methods for surface in mission.surfaces for s in stations_for(mission, surface)]
    plan_travel(robot, order[0], order[1])  # compile the kernels once, outside the timings
    totals = np.zeros(4)
    found = 0
    print(f"{'leg':>16} {'graph / mm':>11} {'graph / s':>10} {'RRT* RS / mm':>13} {'RRT* / s':>9}")
    for k, (a, b) in enumerate(zip(order[:-1], order[1:]), start=1):
        began = time.perf_counter()
        path, why = plan_travel(robot, a, b)
        spent = time.perf_counter() - began
        length, rrt = ompl_travel(robot, a, b, args.budget, args.radius)
        found += length is not None
        graph = path.length_mm if path else float("nan")
        totals += [graph, spent, length or 0.0, rrt]
        shown = f"{length:13.0f}" if length is not None else f"{'none':>13}"
        leg = f"{k:>3} ({a.x:5.0f},{a.y:5.0f})→ {graph:11.0f} {spent:10.3f} {shown} {rrt:9.3f}"
        print(leg + (f"  {why}" if why else ""))
    print(f"total: graph {totals[0]:.0f} mm in {totals[1]:.2f} s; RRT* (Reeds–Shepp, r = {args.radius:g} mm, "
          f"{args.budget:g} s a leg) found {found} of {len(order) - 1}, {totals[2]:.0f} mm in {totals[3]:.2f} s")


if __name__ == "__main__":
    main()
