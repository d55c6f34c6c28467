"""The install's compiled kernels (pdmission.kinematics.native): the same bits as numba's JIT on the same input,
the JIT for a call of other types or after an edit of a kernel's source, and a run that never loads numba."""

import subprocess
import sys

import numpy as np
import pytest
from helpers import kyn28a_normal

import pdmission
import pdmission.kinematics.native as native_module
from pdmission.energy import paper_formula
from pdmission.kinematics import bodies, chain, distances, tool
from pdmission.kinematics.dh import dh_table
from pdmission.kinematics.native import CORE, native
from pdmission.model.frames import Pose, derived_station
from pdmission.planner.scene import SELF_MARGIN_MM, Scene, scene_boxes
from pdmission.plugins import load_registry

built = pytest.mark.skipif(not CORE.current(), reason="the extension is not built here (CI checks that it is)")
MISSION = kyn28a_normal()
JIT = {
    "dh_frames": chain.dh_frames, "scene_pass": bodies.scene_pass, "pair_distances": distances.pair_distances,
    "tool_poses": tool.tool_poses, "tool_points": tool.tool_points, "line_energies": paper_formula.line_energies,
    "move_parts": paper_formula.move_parts, "move_pass": bodies.move_pass,
}  # fmt: skip


def _inputs(name: str, rng: np.random.Generator) -> tuple:
    """Arguments of the types the kernel ``name`` is exported for, drawn with ``rng``."""
    arm = MISSION.arm
    q = np.ascontiguousarray(rng.uniform(arm.lower, arm.upper, (50, arm.n_joints)))
    dh = dh_table(arm)
    if name == "dh_frames":
        return (q, *arm._dh)
    if name in ("scene_pass", "move_pass"):
        calls = []
        scene = Scene(arm, Pose.from_station(derived_station(MISSION, MISSION.surfaces[0])), scene_boxes(MISSION),
                      MISSION.clearance_margin, load_registry().method("tev"))  # fmt: skip
        real = native(name)
        CORE._kernels[name] = lambda *args: calls.append(args) or real(*args)
        try:
            if name == "scene_pass":
                scene._measure(q, scene.margin, SELF_MARGIN_MM)  # the arguments a clearance check passes
            else:
                scene.move_clear(q[0], q[1])  # and a move's check
        finally:
            CORE._kernels[name] = real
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
    if not isinstance(a, np.ndarray):  # a count or an answer
        return type(a) is type(b) and a == b
    return a.dtype == b.dtype and np.array_equal(a, b, equal_nan=True)


@built
@pytest.mark.parametrize("name", sorted(CORE.exports))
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
    monkeypatch.setattr(CORE, "_module", [])
    monkeypatch.setattr(CORE, "_kernels", {})
    monkeypatch.setattr(CORE, "digest", lambda: -1)  # no build has this digest
    assert not CORE.current()
    dh, q = _inputs("tool_points", np.random.default_rng(3))
    np.testing.assert_array_equal(native("tool_points")(dh, q), tool.tool_points(dh, q))
    assert type(native("tool_points")).__name__ == "_Jit"


def test_ruling_the_extension_out_runs_the_jit(monkeypatch):
    monkeypatch.setattr(CORE, "_module", [])
    monkeypatch.setattr(CORE, "_kernels", {})
    monkeypatch.setenv(native_module.JIT_ONLY, "jit")
    assert not CORE.current() and type(native("dh_frames")).__name__ == "_Jit"


def test_the_digest_follows_every_source_file_and_what_a_plugin_calls(tmp_path):
    assert all((CORE.root / relative).is_file() for relative in CORE.sources)
    kernel_modules = {module for module, _, _ in CORE.exports.values()}
    assert {f"pdmission.{relative[:-3].replace('/', '.')}" for relative in CORE.sources} >= kernel_modules
    (tmp_path / "kernel.py").write_text("x = 1\n")
    plugin = native_module.CompiledKernels("probe._native", {}, tmp_path, ["kernel.py"], depends=[CORE])
    before = plugin.digest()
    (tmp_path / "kernel.py").write_text("x = 2\n")
    assert plugin.digest() != before and 0 <= before < 2**60


@built
def test_a_run_on_the_compiled_kernels_never_imports_numba_or_scipy(tmp_path):
    code = (
        "import sys, runpy\nsys.argv = ['pdmission', 'run', 'missions/kyn28a.yaml', '-o', sys.argv[1]]\n"
        "try:\n    runpy.run_module('pdmission', run_name='__main__')\nexcept SystemExit as done:\n    code = done.code\n"
        "print(code, 'numba' in sys.modules, 'scipy' in sys.modules)"
    )
    done = subprocess.run([sys.executable, "-c", code, str(tmp_path / "report.txt")], capture_output=True, text=True)
    assert done.stdout.split() == ["0", "False", "False"], done.stderr


def test_lms_compiled_search_gives_the_jits_answers_restarts_included(monkeypatch):
    from pdmission_solvers.native import KERNELS

    if not KERNELS.current():
        pytest.skip("the solvers' extension is not built here (CI checks that it is)")
    arm = MISSION.arm
    rng = np.random.default_rng(5)
    targets = np.vstack([arm.fk(rng.uniform(arm.lower, arm.upper, (30, arm.n_joints))), [[5000.0, 0, 0]]])

    def solved():
        result = pdmission.solver("lm", MISSION).solve(targets)  # the far target takes every round of restarts
        return result.q, result.residual, result.iterations, result.searches

    compiled = solved()
    assert compiled[3][-1] > 1 and type(KERNELS.get("restart_round")).__name__ != "_Jit"
    monkeypatch.setattr(KERNELS, "_module", [None])
    monkeypatch.setattr(KERNELS, "_kernels", {})
    assert all(np.array_equal(a, b) for a, b in zip(compiled, solved()))
