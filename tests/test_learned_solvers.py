"""The learned solver plugins: training on first use, the model cache, pipelines, and bad settings."""

import numpy as np
import pytest
import yaml
from helpers import KYN28A_NORMAL
from pdmission_solvers.learned_ik import BP, STPSOBP
from typer.testing import CliRunner

from pdmission.cli import app
from pdmission.model.loader import load_mission
from pdmission.model.mission import Stage
from pdmission.planner.runner import run_mission
from pdmission.roles import SolverContext
from pdmission.plugins import load_registry

TINY = {"pool": 300, "draw": 200, "n_particles": 6, "n_iterations": 4, "finetune_epochs": 5, "lstm_epochs": 2,
        "starts": 2, "region": "workspace"}
TINY_BP = {"pool": 300, "draw": 200, "max_epochs": 20, "finetune_epochs": 5, "starts": 2, "region": "workspace"}
MISSION = load_mission("missions/kyn28a-paper.yaml")


def tiny(cls, cache_dir, seed=3, warnings=None, **extra):
    settings = cls.Settings(**{**(TINY_BP if cls is BP else TINY), **extra})
    context = SolverContext(cache_dir=cache_dir, warn=(warnings.append if warnings is not None else print))
    return cls(MISSION.arm, settings, seed, context)


def test_trains_on_first_use_and_answers_inside_the_limits(tmp_path):
    solver = tiny(BP, tmp_path)
    targets = MISSION.arm.fk(MISSION.arm.home_rad)[None] + np.array([[0.0, 0, 0], [50, 50, -200]])
    answer = solver.solve(targets)
    assert MISSION.arm.within_limits(answer.q).all()
    np.testing.assert_allclose(answer.residual, np.linalg.norm(MISSION.arm.fk(answer.q) - targets, axis=-1))
    assert answer.success.tolist() == (answer.residual <= 15.0).tolist()
    assert len(solver.history_) > 1 and solver.fit_time_ > 0


def test_the_cache_is_reused_only_for_the_same_model(tmp_path):
    first = tiny(STPSOBP, tmp_path).fit()
    again = tiny(STPSOBP, tmp_path).fit()
    assert not first.from_cache_ and again.from_cache_
    x = MISSION.arm.fk(MISSION.arm.home_rad)[None]
    np.testing.assert_array_equal(first.solve(x).q, again.solve(x).q)
    assert not tiny(STPSOBP, tmp_path, seed=4).fit().from_cache_
    assert not tiny(STPSOBP, tmp_path, gamma=0.8).fit().from_cache_
    limits = [limit.model_copy(update={"min": limit.min + 5}) for limit in MISSION.arm.limits]
    other = STPSOBP(MISSION.arm.model_copy(update={"limits": limits}), STPSOBP.Settings(**TINY), 3,
                    SolverContext(cache_dir=tmp_path))  # fmt: skip
    assert not other.fit().from_cache_
    assert len(list(tmp_path.iterdir())) == 4
    # what does not change the model does not retrain it: the tolerance judges answers, the home pose and
    # the arm's name play no part in training
    assert tiny(STPSOBP, tmp_path, tolerance=5.0).fit().from_cache_
    renamed = MISSION.arm.model_copy(update={"name": "other", "home": [0, -90, 0, 170, -90, 0]})
    assert STPSOBP(renamed, STPSOBP.Settings(**TINY), 3, SolverContext(cache_dir=tmp_path)).fit().from_cache_
    assert len(list(tmp_path.iterdir())) == 4


def test_a_corrupt_cache_entry_is_retrained_with_a_warning(tmp_path):
    tiny(BP, tmp_path).fit()
    (entry,) = tmp_path.iterdir()
    entry.write_bytes(b"not a model")
    said: list[str] = []
    solver = tiny(BP, tmp_path, warnings=said).fit()
    assert not solver.from_cache_ and len(said) == 1 and "unreadable" in said[0] and "retraining" in said[0]
    assert tiny(BP, tmp_path).fit().from_cache_  # the retrained model replaced the corrupt entry


def test_same_seed_same_model_without_a_cache():
    a, b = tiny(BP, None).fit(), tiny(BP, None).fit()
    np.testing.assert_array_equal(a.model_.params_.numpy(), b.model_.params_.numpy())


@pytest.mark.slow
def test_learned_first_layer_then_lm_reaches_every_target_exactly(tmp_path):
    plan = MISSION.model_copy(update={"methods": ["uhf"], "pipeline": [Stage(solver="stpso-bp", settings=TINY), Stage(solver="spline")]})
    context = SolverContext(cache_dir=tmp_path)
    single = run_mission(plan, load_registry(), None, context)
    dual = run_mission(plan, load_registry(), ["stpso-bp", "lm"], context)
    assert single.pipeline == ["stpso-bp", "spline"] and dual.pipeline == ["stpso-bp", "lm", "spline"]
    assert max(t.error_mm for t in single.targets) > 1.0  # the learned layer alone is coarse
    assert max(t.error_mm for t in dual.targets) < 1e-3


@pytest.mark.parametrize(
    "settings, words",
    [
        ({"n_particles": 0}, "n_particles: pso-bp: Input should be greater than or equal to 2"),
        ({"learning_rate": -0.1}, "learning_rate: pso-bp: Input should be greater than 0"),
        ({"split": [0.5, 0.3, 0.3]}, "must be three positive fractions that sum to 1"),
        ({"particles": 10}, "particles: pso-bp: unknown setting"),
    ],
)
def test_impossible_settings_exit_2_with_one_line(tmp_path, settings, words):
    data = MISSION.model_dump(mode="json")
    data["pipeline"] = [{"solver": "pso-bp", "settings": settings}, {"solver": "spline"}]
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(data))
    result = CliRunner().invoke(app, ["run", str(path), "--cache-dir", str(tmp_path / "cache")])
    assert result.exit_code == 2
    lines = result.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"error: {path}: pipeline[0].settings"), result.stderr
    assert words in lines[0], lines[0]


def test_cuda_without_a_gpu_is_bad_input():
    result = CliRunner().invoke(app, ["run", "missions/kyn28a-paper.yaml", "--solver", "bp", "--device", "cuda"])
    assert result.exit_code == 2
    assert result.stderr.splitlines() == ["error: --device: CUDA was asked for but no CUDA device is available"]


def test_train_command_trains_then_loads(tmp_path):
    data = MISSION.model_dump(mode="json")
    data["pipeline"] = [{"solver": "bp", "settings": TINY_BP}, {"solver": "spline"}]
    path = tmp_path / "m.yaml"
    path.write_text(yaml.safe_dump(data))
    args = ["train", "bp", str(path), "--cache-dir", str(tmp_path / "cache")]
    first, second = CliRunner().invoke(app, args), CliRunner().invoke(app, args)
    assert first.exit_code == 0 and "bp: trained in" in first.stdout and "test split: mean error" in first.stdout
    assert second.exit_code == 0 and "loaded from the cache" in second.stdout
    forced = CliRunner().invoke(app, [*args, "--force"])
    assert "bp: trained in" in forced.stdout


def test_learned_solvers_are_trainable_and_default_to_the_mission_region():
    from pdmission import Trainable
    from pdmission.model.frames import mission_points_base
    from pdmission.planner.pipeline import solver_from_stage

    solver = solver_from_stage(MISSION, load_registry(), Stage(solver="stpso-bp"), "--solver", 1, SolverContext())
    assert isinstance(solver, Trainable) and solver.settings.region == "mission"
    low, high = solver.region_box()
    points = mission_points_base(MISSION)
    np.testing.assert_allclose(low, points.min(axis=0) - 50.0)
    np.testing.assert_allclose(high, points.max(axis=0) + 50.0)
    # every station's targets sit on its face, 577 mm in front of the base: the home tool point is 100 mm off
    np.testing.assert_allclose(points[:, 0], 577.0)
    with pytest.raises(ValueError, match="region 'mission' needs the mission's targets"):
        STPSOBP(MISSION.arm, STPSOBP.Settings(), 1).region_box()


def test_a_mission_region_trains_there_and_is_its_own_cache_entry(tmp_path):
    from pdmission.model.frames import mission_points_base

    points = mission_points_base(MISSION)
    mission = tiny(BP, tmp_path, region="mission", pool=2000)
    mission.mission_points_mm = points
    mission.fit()
    workspace = tiny(BP, tmp_path).fit()
    assert not mission.from_cache_ and not workspace.from_cache_ and len(list(tmp_path.iterdir())) == 2
    low, high = mission.region_box()
    assert (np.array(mission.model_.network_.x_low) >= low).all() and (np.array(mission.model_.network_.x_high) <= high).all()
    moved = tiny(BP, tmp_path, region="mission", pool=2000)
    moved.mission_points_mm = points + [0.0, 0.0, 50.0]  # other targets: another region, another model
    assert not moved.fit().from_cache_
    wider = tiny(BP, tmp_path, region="mission", pool=2000, margin=80.0)  # a wider box: another model
    wider.mission_points_mm = points
    assert not wider.fit().from_cache_
    assert tiny(BP, tmp_path, margin=80.0).fit().from_cache_  # the whole workspace has no margin to widen
    assert "region mission" in mission.describe_training() and "bp " in mission.describe_training()


def test_the_mission_region_holds_every_target_in_the_frame_of_every_station_that_may_serve_it():
    """With several stations per surface, a target is reached from one of them: the region's points are in
    each station's base frame, not only the first's."""
    from pdmission.model.frames import Pose, mission_points_base, stations_for

    mission = load_mission(str(KYN28A_NORMAL))
    points = mission_points_base(mission)
    for surface in mission.surfaces:
        for station in stations_for(mission, surface):
            for feature in surface.features:
                here = Pose.from_station(station).to_base(np.asarray(feature.points, dtype=float))
                assert all(np.isclose(points, p).all(axis=1).any() for p in here), (surface.name, station, feature.name)


def test_a_setting_added_at_its_neutral_value_retrains_nothing_the_cache_holds(tmp_path, monkeypatch):
    """A model kept before ``finetune_halving`` existed (its estimator's parameters without it) is found again by
    a solver at ``finetune_halving: 0``, which trains the same; a race (``finetune_halving: 4``) is trained anew."""
    from pdmission_solvers.learned._base import LearnedIKEstimator as LearnedIK

    real = LearnedIK.get_params
    monkeypatch.setattr(LearnedIK, "get_params", lambda self: {k: v for k, v in real(self).items()
                                                               if k != "finetune_halving"})  # fmt: skip
    assert not tiny(BP, tmp_path).fit().from_cache_  # kept as a release before the setting kept it
    monkeypatch.setattr(LearnedIK, "get_params", real)
    assert tiny(BP, tmp_path).fit().from_cache_
    assert not tiny(BP, tmp_path, finetune_halving=4).fit().from_cache_


def test_a_model_kept_before_the_fine_tunes_margin_is_not_reused_at_its_default(tmp_path, monkeypatch):
    """The margin (``finetune_margin``, default 0.25) stops starts that all ran before: a model kept before the
    setting existed is trained anew at the default, and found again by a solver with the margin off (None)."""
    from pdmission_solvers.learned._base import LearnedIKEstimator as LearnedIK

    real = LearnedIK.get_params
    monkeypatch.setattr(LearnedIK, "get_params", lambda self: {k: v for k, v in real(self).items()
                                                               if k != "finetune_margin"})  # fmt: skip
    assert not tiny(BP, tmp_path).fit().from_cache_
    monkeypatch.setattr(LearnedIK, "get_params", real)
    assert not tiny(BP, tmp_path).fit().from_cache_
    assert tiny(BP, tmp_path, finetune_margin=None).fit().from_cache_
