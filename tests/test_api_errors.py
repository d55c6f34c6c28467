"""The Python API raises only what docs/python-api.md lists: a MissionError (naming the argument) for any argument of
the wrong type or range, never numpy's, pydantic's or pathlib's own errors; and its outputs never replace an input."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest
import yaml

from helpers import uhf_front_windows

import pdmission

ROOT = Path(__file__).resolve().parents[1]
MISSION = ROOT / "missions" / "kyn28a-paper.yaml"
SMALL: dict[str, Any] = uhf_front_windows()


@pytest.mark.parametrize(
    "options, field",
    [
        ({"seed": -1}, "seed"),
        ({"seed": "x"}, "seed"),
        ({"seed": 2**70}, "seed"),
        ({"seed": 1.5}, "seed"),
        ({"seed": True}, "seed"),
        ({"solvers": 5}, "solvers"),
        ({"solvers": ["lm", 3]}, "solvers"),
        ({"solvers": "no-such"}, "--solver"),
        ({"energy": 5}, "energy"),
    ],
)
def test_a_bad_argument_of_plan_is_a_mission_error_naming_it(options, field):
    with pytest.raises(pdmission.MissionError) as error:
        pdmission.plan(MISSION, **options)
    assert error.value.field == field and "\n" not in str(error.value)


@pytest.mark.parametrize("mission", [42, None, 3.5, ["a"]])
def test_a_mission_of_the_wrong_kind_is_a_mission_error(mission):
    with pytest.raises(pdmission.MissionError) as error:
        pdmission.plan(mission)
    assert error.value.field == "mission"


def test_mission_data_is_read_as_a_mission_file_is():
    with pytest.raises(pdmission.MissionError) as error:
        pdmission.plan({**SMALL, "seed": -3})
    assert error.value.field == "seed"
    assert pdmission.parse_mission(SMALL).name == SMALL["name"]
    with pytest.raises(pdmission.MissionError, match="unknown key"):
        pdmission.parse_mission({**SMALL, "colour": "red"})


def test_one_solver_name_is_one_solver_not_its_letters():
    planned = pdmission.plan(SMALL, solvers="lm", seed=2**63 - 1)
    assert planned.result.pipeline == ["lm", "spline"] and planned.result.seed == 2**63 - 1


WRONG_KINDS = [
    lambda: pdmission.solver("lm", mission=42),
    lambda: pdmission.solver(5),
    lambda: pdmission.energy_model(5),
    lambda: pdmission.energy_model(mission=object()),
]


@pytest.mark.parametrize("call", WRONG_KINDS)
def test_solver_and_energy_model_arguments_of_the_wrong_kind_are_mission_errors(call):
    with pytest.raises(pdmission.MissionError):
        call()


def test_the_planned_missions_outputs_never_replace_its_inputs(tmp_path):
    mission = tmp_path / "m.yaml"
    mission.write_text(yaml.safe_dump(SMALL), encoding="utf-8")
    planned = pdmission.plan(mission, solvers=["lm"])
    before = mission.read_bytes()
    for write in (planned.html, planned.export):
        with pytest.raises(pdmission.MissionError, match="would replace it"):
            write(mission)
    assert mission.read_bytes() == before
    assert planned.export(tmp_path / "out.csv").stat().st_size > 0

