"""A move's clearance check at the motion resolution, certified: the reach bound it rests on, and its verdicts
against measuring every pose (:meth:`Scene.move_clear`, :func:`pdmission.kinematics.bodies.move_pass`)."""

import numpy as np
import pytest
from helpers import kyn28a_normal

from pdmission.kinematics.bodies import CLEAR, move_pass
from pdmission.model.frames import Pose, derived_station
from pdmission.planner.chassis import chassis_boxes
from pdmission.planner.scene import SELF_MARGIN_MM, Scene, coal_distances, scene_boxes
from pdmission.plugins import load_registry

MISSION = kyn28a_normal()
STATION = derived_station(MISSION, MISSION.surfaces[0])
POSE = Pose.from_station(STATION)
REGISTRY = load_registry()
ARM = MISSION.arm


def scene(method: str | None) -> Scene:
    boxes = scene_boxes(MISSION) + chassis_boxes(MISSION, STATION)
    return Scene(ARM, POSE, boxes, MISSION.clearance_margin, REGISTRY.method(method) if method else None)


def moves(count: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """Short random moves (about 0.4 rad a joint) from random poses: many pass near the cabinet or the floor."""
    rng = np.random.default_rng(seed)
    a = rng.uniform(ARM.lower, ARM.upper, (count, ARM.n_joints))
    return a, np.clip(a + rng.normal(0.0, 0.4, a.shape), ARM.lower, ARM.upper)


@pytest.mark.parametrize("method", ["tev", "uhf"])  # a box and a cylinder on the flange
def test_no_distance_changes_faster_than_the_reach_bound_allows(method):
    """What the certificate rests on: between two poses a body's distance to a box (the housing's, exactly, and by
    its pieces) changes by at most ``reach`` · |Δq|, and two bodies' distance by at most twice that."""
    s = scene(method)
    rng = np.random.default_rng(2)
    a = rng.uniform(ARM.lower, ARM.upper, (300, ARM.n_joints))
    b = a + rng.normal(0.0, 0.02, a.shape)  # near poses, where the bound is tightest
    allowed = (np.abs(b - a) * s._certified_reach).sum(axis=1)
    for first, second in ((s.distances(a), s.distances(b)), (coal_distances(s, a), coal_distances(s, b))):
        counted = np.isfinite(first)  # all but the base column on what it stands on
        change = np.abs(np.subtract(first, second, out=np.zeros_like(first), where=counted)).max(axis=(1, 2))
        assert (change <= allowed + 1e-9).all()
        assert (change > 0.5 * allowed).any()  # and the bound is not loose everywhere
    own = np.abs(s.self_distances(a) - s.self_distances(b)).max(axis=1)
    assert (own <= 2 * allowed + 1e-9).all()


@pytest.mark.parametrize(("method", "seed"), [("ae", 1), ("tev", 2), ("uhf", 3), (None, 4)])
def test_a_certified_move_check_gives_the_verdict_of_every_pose_measured(method, seed):
    """The certified check leaves poses out; measuring every one of them (the dense check) never finds a pose
    that is not clear on a move it passes, nor passes one it blocks."""
    s = scene(method)
    a, b = moves(300, seed)
    certified = np.array([s.move_clear(x, y) for x, y in zip(a, b)])
    dense = np.array([bool(s.clear(s.along(x, y)).all()) for x, y in zip(a, b)])
    assert np.array_equal(certified, dense)
    assert 30 < certified.sum() < len(certified) - 30  # both verdicts, many times


def test_the_check_measures_few_poses_of_a_move_far_from_everything():
    s = scene("tev")
    home = ARM.home_rad
    away = home + np.radians([30.0, 0.0, 0.0, 0.0, 0.0, 0.0])  # the arm up, turned on its base
    steps = int(s.steps(home, away)[0])
    verdict, _, measured = move_pass(
        home, away, steps, s._certified_reach, s._dh, s._rotation, s._origin, s.radii, float(s.sensor_length),
        s.has_sensor, s._pieces, float(s._piece_radius), s._lower, s._upper, s._stands_on, float(s.margin),
        s.self_pairs, SELF_MARGIN_MM, s._sensor_pairs(),
    )  # fmt: skip
    assert verdict == CLEAR and s.clear(s.along(home, away)).all()
    assert steps > 50 and measured < steps / 5


def test_a_move_asked_again_is_answered_the_same():
    s = scene("tev")
    a, b = moves(40, seed=3)
    first = [s.move_clear(x, y) for x, y in zip(a, b)]
    assert [s.move_clear(x.copy(), y.copy()) for x, y in zip(a, b)] == first
    assert len(s._moves) == len(a)
