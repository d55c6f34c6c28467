"""URDF arms bring their own shapes: each link's capsule holds its collision geometry (boxes, spheres, cylinders
exactly, meshes through their vertices, read with trimesh relative to the URDF), ``link_radii`` overrides them, a
missing mesh is one line naming the file and the link, and a Panda-like arm with mesh collisions passes the
self-collision check that 50 mm capsules fail."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import trimesh
import yaml

import pdmission
from pdmission.model.frames import Pose
from pdmission.model.mission import Station
from pdmission.model.urdf import arm_fields
from pdmission.planner.scene import Box, Scene
from pdmission.plugins import load_registry

ROOT = Path(__file__).resolve().parents[1]
HALF_PI = repr(math.pi / 2)


def two_links(folder: Path, shape: str) -> Path:
    """A 2-joint arm: link 1 from the floor to (0, 0, 400) mm holding ``shape`` (a collision's XML, link 1's frame,
    which is the base frame at the zero pose); link 2 a 30 mm cylinder along its 300 mm segment to the tip."""
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / "two.urdf"
    path.write_text(
        f"""<robot name="two">
  <link name="base"/>
  <link name="one">{shape}</link>
  <link name="two"><collision><origin xyz="0.15 0 0" rpy="0 {HALF_PI} 0"/>
    <geometry><cylinder radius="0.03" length="0.3"/></geometry></collision></link>
  <link name="tip"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="one"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="10" velocity="1"/></joint>
  <joint name="j2" type="revolute"><parent link="one"/><child link="two"/><origin xyz="0 0 0.4" rpy="{HALF_PI} 0 0"/>
    <axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="10" velocity="1"/></joint>
  <joint name="t" type="fixed"><parent link="two"/><child link="tip"/><origin xyz="0.3 0 0"/></joint>
</robot>"""
    )
    return path


def _radii(path: Path, **given) -> list[float]:
    chain = {"urdf": str(path), "base_link": "base", "tip_link": "tip"}
    return arm_fields(path, "base", "tip", {**chain, **given})["link_radii"]


def _collision(geometry: str, xyz: str = "0 0 0.2", rpy: str = "0 0 0") -> str:
    return f'<collision><origin xyz="{xyz}" rpy="{rpy}"/><geometry>{geometry}</geometry></collision>'


@pytest.mark.parametrize(
    "shape, radius",
    [
        (_collision('<box size="0.1 0.1 0.2"/>'), math.hypot(50, 50)),  # its corners
        (_collision('<sphere radius="0.03"/>', xyz="0.1 0 0.2"), 130.0),  # its centre's distance plus its radius
        (_collision('<cylinder radius="0.04" length="0.5"/>'), math.hypot(40, 50)),  # on the segment, 50 mm past it
        (_collision('<cylinder radius="0.04" length="0.2"/>'), 40.0),  # on the segment, within it
        (_collision('<cylinder radius="0.02" length="0.2"/>', rpy=f"0 {HALF_PI} 0"), math.hypot(100, 20)),  # across it
        (_collision('<box size="0.1 0.1 0.2"/>') + _collision('<sphere radius="0.01"/>', xyz="0 0.2 0.4"), 210.0),
    ],
    ids=["box", "sphere", "cylinder-past-the-end", "cylinder-within", "cylinder-across", "two-shapes"],
)
def test_each_primitive_is_held_by_the_smallest_capsule_around_its_links_segment(tmp_path, shape, radius):
    one, two = _radii(two_links(tmp_path, shape))
    assert one == pytest.approx(radius, rel=2e-5)  # a cylinder across the segment: its rim bounded by a polygon
    assert one >= radius - 1e-9
    assert two == 30.0  # a cylinder along its segment: exactly its radius


@pytest.mark.parametrize("scale, radius", [("1 1 1", math.hypot(50, 50)), ("2 2 1", math.hypot(100, 100))])
def test_a_mesh_is_held_through_its_vertices_read_relative_to_the_urdf(tmp_path, scale, radius):
    (tmp_path / "arm" / "meshes").mkdir(parents=True)
    trimesh.creation.box(extents=(0.1, 0.1, 0.2)).export(tmp_path / "arm" / "meshes" / "box.stl")
    mesh = _collision(f'<mesh filename="meshes/box.stl" scale="{scale}"/>')
    path = two_links(tmp_path / "arm", mesh)
    assert _radii(path)[0] == pytest.approx(radius, rel=1e-6)  # an STL keeps float32 vertices
    packaged = two_links(tmp_path / "arm" / "urdf", mesh.replace("meshes/", "package://arm/meshes/"))
    assert _radii(packaged)[0] == pytest.approx(radius, rel=1e-6)  # package://arm/… under the folder named arm


def test_link_radii_given_in_the_mission_win_over_the_fitted_ones(tmp_path):
    path = two_links(tmp_path, _collision('<sphere radius="0.03"/>'))
    assert _radii(path) == [30.0, 30.0]
    assert _radii(path, link_radii=[70.0, 20.0]) == [70.0, 20.0]


def test_a_missing_mesh_is_one_line_naming_the_file_and_the_link(tmp_path):
    path = two_links(tmp_path, _collision('<mesh filename="meshes/gone.stl"/>'))
    mission = yaml.safe_load((ROOT / "missions" / "ur5e-demo.yaml").read_text())
    mission["arm"] = {"urdf": str(path), "base_link": "base", "tip_link": "tip"}
    file = tmp_path / "m.yaml"
    file.write_text(yaml.safe_dump(mission))
    command = [sys.executable, "-m", "pdmission", "validate", str(file)]
    done = subprocess.run(command, capture_output=True, text=True, cwd=ROOT)
    assert done.returncode == 2 and done.stdout == "" and len(done.stderr.splitlines()) == 1, done.stderr
    assert "arm.urdf: link 'one': its collision mesh meshes/gone.stl is not a file" in done.stderr
    assert str(tmp_path / "meshes" / "gone.stl") in done.stderr and "Traceback" not in done.stderr


PANDA = [
    ("0 0 0.333", "0 0 0"), ("0 0 0", f"-{HALF_PI} 0 0"), ("0 -0.316 0", f"{HALF_PI} 0 0"),
    ("0.0825 0 0", f"{HALF_PI} 0 0"), ("-0.0825 0.384 0", f"-{HALF_PI} 0 0"), ("0 0 0", f"{HALF_PI} 0 0"),
    ("0.088 0 0", f"{HALF_PI} 0 0"),
]  # fmt: skip
"""The Franka Panda's joint origins (xyz m, rpy rad), as franka_description writes them."""
PANDA_LIMITS = [(-2.8973, 2.8973), (-1.7628, 1.7628), (-2.8973, 2.8973), (-3.0718, -0.0698), (-2.8973, 2.8973),
                (-0.0175, 3.7525), (-2.8973, 2.8973)]  # fmt: skip


def panda_like(folder: Path) -> Path:
    """The Panda's chain, each moving link's collision a 30 mm ball mesh (an STL written by trimesh) at its origin."""
    (folder / "meshes").mkdir(parents=True)
    trimesh.creation.icosphere(subdivisions=2, radius=0.03).export(folder / "meshes" / "ball.stl")
    ball = '<collision><geometry><mesh filename="meshes/ball.stl"/></geometry></collision>'
    body = ['<robot name="panda-like">'] + [f'<link name="link{i}">{ball if i else ""}</link>' for i in range(8)]
    for i, ((xyz, rpy), (lower, upper)) in enumerate(zip(PANDA, PANDA_LIMITS)):
        body.append(
            f'<joint name="joint{i + 1}" type="revolute"><parent link="link{i}"/><child link="link{i + 1}"/>'
            f'<origin xyz="{xyz}" rpy="{rpy}"/><axis xyz="0 0 1"/>'
            f'<limit lower="{lower}" upper="{upper}" effort="87" velocity="2.175"/></joint>'
        )
    body.append('<link name="flange"/><joint name="joint8" type="fixed"><parent link="link7"/><child link="flange"/>'
                '<origin xyz="0 0 0.107"/></joint></robot>')  # fmt: skip
    path = folder / "panda.urdf"
    path.write_text("\n".join(body))
    return path


def test_a_panda_like_arm_with_mesh_collisions_passes_the_self_collision_check_that_50_mm_capsules_fail(tmp_path):
    path = panda_like(tmp_path)
    fields = arm_fields(path, "link0", "flange", {"urdf": str(path), "base_link": "link0", "tip_link": "flange"})
    arm = pdmission.Arm(**fields)
    assert arm.home == pytest.approx([0, 0, 0, -90, 0, 0, 0], abs=1e-3)  # joint 4's range excludes 0: its middle
    assert min(arm.radii) == pytest.approx(30.0, rel=1e-6) and max(arm.radii) < 50.0 * 3
    far = [Box("cabinet", np.array([-5e3, -5e3, 0.0]), np.array([-4e3, -4e3, 1.0])),
           Box("floor", np.array([-1e4, -1e4, -1e4]), np.array([1e4, 1e4, -5e3]))]  # fmt: skip
    pose, uhf = Pose.from_station(Station(x=1000, y=0, heading=180)), load_registry().method("uhf")
    assert Scene(arm, pose, far, 0.0, uhf).report(arm.home_rad)[1] == ""
    wide = arm.model_copy(update={"link_radii": [50.0] * 7})
    assert "link 5 and sensor overlap by" in Scene(wide, pose, far, 0.0, uhf).report(wide.home_rad)[1]
