"""The install's compiled kernels (pdmission.kinematics.native): the same bits as numba's JIT on the same input,
the JIT for a call of other types or after an edit of a kernel's source, and a run that never loads numba."""

import subprocess
import sys

import numpy as np
import pytest
from helpers import kyn28a_normal

import pdmission.kinematics.native as native_module
from pdmission.energy import paper_formula
from pdmission.kinematics import bodies, chain, distances, tool
from pdmission.kinematics.dh import dh_table
from pdmission.kinematics.native import EXPORTS, is_native, native
from pdmission.model.frames import Pose, derived_station
from pdmission.planner.scene import SELF_MARGIN_MM, Scene, scene_boxes
from pdmission.plugins import load_registry

built = pytest.mark.skipif(not is_native(), reason="the extension is not built here (CI checks that it is)")
MISSION = kyn28a_normal()
JIT = {
    "dh_frames": chain.dh_frames, "scene_pass": bodies.scene_pass, "pair_distances": distances.pair_distances,
    "tool_poses": tool.tool_poses, "tool_points": tool.tool_points, "line_energies": paper_formula.line_energies,
    "move_parts": paper_formula.move_parts,
}  # fmt: skip


def _inputs(name: str, rng: np.random.Generator) -> tuple:
    """Arguments of the types the kernel ``name`` is exported for, drawn with ``rng``."""
    arm = MISSION.arm
    q = np.ascontiguousarray(rng.uniform(arm.lower, arm.upper, (50, arm.n_joints)))
    dh = dh_table(arm)
    if name == "dh_frames":
        return (q, *arm._dh)
    if name == "scene_pass":
        calls = []
        scene = Scene(arm, Pose.from_station(derived_station(MISSION, MISSION.surfaces[0])), scene_boxes(MISSION),
                      MISSION.clearance_margin, load_registry().method("tev"))  # fmt: skip
        real = native("scene_pass")
        native_module._kernels["scene_pass"] = lambda *args: calls.append(args) or real(*args)
        try:
            scene._measure(q, scene.margin, SELF_MARGIN_MM)  # the arguments a clearance check passes
        finally:
            native_module._kernels["scene_pass"] = real
        return calls[0]
    if name == "pair_distances":
        a, b, lower = rng.uniform(-500, 500, (3, 40, 3))
        return a, b, rng.uniform(0, 60, 40), rng.random(40) < 0.2, lower, lower + rng.uniform(1, 300, (40, 3)), 80.0
    if name in ("tool_poses", "tool_points"):
        return dh, q
    q_b = np.ascontiguousarray(rng.uniform(arm.lower, arm.upper, q.shape))
    rise, path = rng.uniform(-400, 400, 50), rng.uniform(0, 900, 50)
    if name == "line_energies":
        return rng.uniform(0.1, 5, 3 * arm.n_joints + 3), q, q_b, rise, path
    return rng.uniform(0.1, 5, arm.n_joints), 20.0, 9.81, 0.1, q, q_b, rng.uniform(0.5, 3, 50), rise, path


def _same(a, b) -> bool:
    if isinstance(a, tuple):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b))
    return a.dtype == b.dtype and np.array_equal(a, b, equal_nan=True)


@built
@pytest.mark.parametrize("name", sorted(EXPORTS))
def test_each_compiled_kernel_gives_the_jits_bits(name):
    args = _inputs(name, np.random.default_rng(7))
    compiled = native(name)
    assert compiled is not JIT[name] and compiled.__module__ == native_module.__name__
    assert _same(compiled(*args), JIT[name](*args))


@built
def test_a_call_of_other_types_goes_to_the_jit_and_still_answers():
    args = _inputs("dh_frames", np.random.default_rng(1))
    wanted = chain.dh_frames(*args)
    as_float32 = (args[0].astype(np.float32), *args[1:])  # the extension would read these bytes as float64
    np.testing.assert_allclose(native("dh_frames")(*as_float32), wanted, atol=1e-3)
    strided = (np.repeat(args[0], 2, axis=0)[::2], *args[1:])  # not C-contiguous
    np.testing.assert_array_equal(native("dh_frames")(*strided), wanted)
    scalar_as_int = _inputs("pair_distances", np.random.default_rng(2))[:-1] + (80,)
    assert _same(native("pair_distances")(*scalar_as_int), distances.pair_distances(*scalar_as_int))


def test_an_edited_kernel_source_makes_the_extension_stale(monkeypatch):
    monkeypatch.setattr(native_module, "_state", [])
    monkeypatch.setattr(native_module, "_kernels", {})
    monkeypatch.setattr(native_module, "source_digest", lambda: -1)  # no build has this digest
    assert not is_native()
    dh, q = _inputs("tool_points", np.random.default_rng(3))
    np.testing.assert_array_equal(native("tool_points")(dh, q), tool.tool_points(dh, q))
    assert type(native("tool_points")).__name__ == "_Jit"


def test_the_digest_follows_every_source_file():
    root = native_module._ROOT
    assert all((root / relative).is_file() for relative in native_module.SOURCES)
    kernel_modules = {module for module, _, _ in EXPORTS.values()}
    assert {f"pdmission.{relative[:-3].replace('/', '.')}" for relative in native_module.SOURCES} >= kernel_modules


@built
def test_a_run_on_the_compiled_kernels_never_imports_numba_or_scipy(tmp_path):
    code = (
        "import sys, runpy\nsys.argv = ['pdmission', 'run', 'missions/kyn28a.yaml', '-o', sys.argv[1]]\n"
        "try:\n    runpy.run_module('pdmission', run_name='__main__')\nexcept SystemExit as done:\n    code = done.code\n"
        "print(code, 'numba' in sys.modules, 'scipy' in sys.modules)"
    )
    done = subprocess.run([sys.executable, "-c", code, str(tmp_path / "report.txt")], capture_output=True, text=True)
    assert done.stdout.split() == ["0", "False", "False"], done.stderr
