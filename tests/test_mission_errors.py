"""Bad mission files: each is rejected with exit code 2 and one line naming the file, the field and the reason."""

from __future__ import annotations

import copy
import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest
import yaml
from helpers import assert_one_line_error, invoke
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from pdmission.errors import EXIT_BAD_INPUT, MissionError
from pdmission.model.arm import paper_arm
from pdmission.model.loader import load_mission, parse_mission
from pdmission.model.mission import Mission

MISSION = Path(__file__).resolve().parents[1] / "missions" / "kyn28a-paper.yaml"
VALID: dict[str, Any] = yaml.safe_load(MISSION.read_text(encoding="utf-8"))


# ---------------------------------------------------------------- the broken missions


def _set(path: tuple[Any, ...], value: Any) -> Callable[[dict[str, Any]], None]:
    def mutate(data: dict[str, Any]) -> None:
        *parents, last = path
        for part in parents:
            data = data[part]
        data[last] = value

    return mutate


def _delete(path: tuple[Any, ...]) -> Callable[[dict[str, Any]], None]:
    def mutate(data: dict[str, Any]) -> None:
        *parents, last = path
        for part in parents:
            data = data[part]
        del data[last]

    return mutate


def _arm_with(table: str, row: int, key: str, value: float) -> Callable[[dict[str, Any]], None]:
    def mutate(data: dict[str, Any]) -> None:
        arm = paper_arm().model_dump()
        arm[table][row][key] = value
        data["arm"] = arm

    return mutate


def _reversed_pipeline(data: dict[str, Any]) -> None:
    data["pipeline"].reverse()


def _facing(**override: Any) -> Callable[[dict[str, Any]], None]:
    def mutate(data: dict[str, Any]) -> None:
        data["method_overrides"] = {"tev": {"approach": "normal", **override}}

    return mutate


def _analytic_on(table: str, row: int, key: str, value: float) -> Callable[[dict[str, Any]], None]:
    def mutate(data: dict[str, Any]) -> None:
        _arm_with(table, row, key, value)(data)
        data["pipeline"][0] = {"solver": "analytic"}

    return mutate


def _from_dict(mutate: Callable[[dict[str, Any]], None]) -> Callable[[Path], Path]:
    def make(tmp_path: Path) -> Path:
        data = copy.deepcopy(VALID)
        mutate(data)
        path = tmp_path / "mission.yaml"
        path.write_text(yaml.safe_dump(data, sort_keys=False, allow_unicode=True), encoding="utf-8")
        return path

    return make


def _from_text(text: str | bytes) -> Callable[[Path], Path]:
    def make(tmp_path: Path) -> Path:
        path = tmp_path / "mission.yaml"
        if isinstance(text, bytes):
            path.write_bytes(text)
        else:
            path.write_text(text, encoding="utf-8")
        return path

    return make


def _valid_text_with(old: str, new: str) -> Callable[[Path], Path]:
    text = MISSION.read_text(encoding="utf-8")
    assert old in text
    return _from_text(text.replace(old, new, 1))


CABINET_LINE = "cabinet: {name: KYN28A-12, width: 650, depth: 1500, height: 2300}"

# (id, how to build the file, the field path it must name (None: the file as a whole), words of the reason)
CASES: list[tuple[str, Callable[[Path], Path], str | None, tuple[str, ...]]] = [
    ("yaml-syntax", _from_text("name: [unclosed\ncabinet: {width: 1\n"), None, ("YAML syntax error", "line 2")),
    ("empty-file", _from_text(""), None, ("empty",)),
    ("blank-file", _from_text("  \n\n"), None, ("empty",)),
    ("only-comments", _from_text("# nothing here\n"), None, ("no mission",)),
    ("missing-path", lambda tmp_path: tmp_path / "nowhere.yaml", None, ("no such file",)),
    ("directory", lambda tmp_path: tmp_path, None, ("directory",)),
    ("not-utf8", _from_text(b"name: \xff\xfe\x00\n"), None, ("cannot be read",)),
    ("top-level-list", _from_text("- name: a\n- name: b\n"), None, ("expected a mapping", "list")),
    ("top-level-scalar", _from_text("42\n"), None, ("expected a mapping", "int")),
    ("wrong-type", _from_dict(_set(("cabinet", "width"), "wide")), "cabinet.width", ("valid number",)),
    ("wrong-type-list", _from_dict(_set(("methods",), "ae")), "methods", ("valid list",)),
    (
        "wrong-type-point",
        _from_dict(_set(("surfaces", 1, "features", 0, "points", 0), [-750, "high", 1878.33])),
        "surfaces[1].features[0].points[0][1]",
        ("valid number",),
    ),
    ("missing-field", _from_dict(_delete(("cabinet", "height"))), "cabinet.height", ("missing field",)),
    ("missing-field-nested", _from_dict(_delete(("surfaces", 2, "plane"))), "surfaces[2].plane", ("missing field",)),
    ("missing-top-field", _from_dict(_delete(("surfaces",))), "surfaces", ("missing field",)),
    ("unknown-key", _from_dict(_set(("cabinet", "colour"), "grey")), "cabinet.colour", ("unknown key", "width")),
    ("unknown-top-key", _from_dict(_set(("robot",), "x")), "robot", ("unknown key", "cabinet")),
    (
        "unknown-key-nested",
        _from_dict(_set(("surfaces", 1, "features", 3, "colour"), "grey")),
        "surfaces[1].features[3].colour",
        ("unknown key", "points"),
    ),
    ("unknown-key-multiline", _from_dict(_set(("cabinet", "a\nb"), 1)), "cabinet.a b", ("unknown key",)),
    ("negative-width", _from_dict(_set(("cabinet", "width"), -650)), "cabinet.width", ("greater than 0",)),
    ("zero-height", _from_dict(_set(("cabinet", "height"), 0)), "cabinet.height", ("greater than 0",)),
    ("zero-depth", _from_dict(_set(("cabinet", "depth"), 0.0)), "cabinet.depth", ("greater than 0",)),
    ("negative-clearance", _from_dict(_set(("station_clearance",), -1)), "station_clearance", ("greater than 0",)),
    (
        "point-off-surface",
        _from_dict(_set(("surfaces", 0, "features", 1, "points", 0), [5, -325, 1562.08])),
        "surfaces[0].features[1].points[0]",
        ("off surface 'front'",),
    ),
    (
        "point-outside-face",
        _from_dict(_set(("surfaces", 2, "features", 4, "points", 0), [-1500, 0, 2400])),
        "surfaces[2].features[4].points[0]",
        ("outside the face",),
    ),
    (
        "plane-not-a-face",
        _from_dict(_set(("surfaces", 1, "plane", "value"), 300)),
        "surfaces[1].plane.value",
        ("not a face",),
    ),
    ("inward-normal", _from_dict(_set(("surfaces", 0, "normal"), [-1, 0, 0])), "surfaces[0].normal", ("outward",)),
    ("unknown-method", _from_dict(_set(("methods", 1), "xray")), "methods[1]", ("unknown detection method 'xray'",)),
    ("duplicate-method", _from_dict(_set(("methods", 2), "ae")), "methods[2]", ("appears twice",)),
    (
        "unknown-solver",
        _from_dict(_set(("pipeline", 0, "solver"), "nope")),
        "pipeline[0].solver",
        ("unknown solver 'nope'", "lm"),
    ),
    (
        "unknown-solver-setting",
        _from_dict(_set(("pipeline", 0, "settings", "foo"), 1)),
        "pipeline[0].settings.foo",
        ("unknown setting",),
    ),
    (
        "bad-solver-setting",
        _from_dict(_set(("pipeline", 1, "settings", "samples_per_move"), 1)),
        "pipeline[1].settings.samples_per_move",
        ("greater than or equal to 2",),
    ),
    ("pipeline-order", _from_dict(_reversed_pipeline), "pipeline", ("ik solver first",)),
    (
        "joint-limit-min-above-max",
        _from_dict(_arm_with("limits", 2, "min", 90)),
        "arm.limits[2]",
        ("min (90) is greater than max (80)",),
    ),
    ("infinite-height", _from_dict(_set(("cabinet", "height"), math.inf)), "cabinet.height", ("finite number",)),
    ("nan-mass", _from_dict(_set(("energy", "arm_mass"), math.nan)), "energy.arm_mass", ("finite number",)),
    (
        "nan-on-the-plane",
        _from_dict(_set(("surfaces", 0, "features", 0, "points", 0), [math.nan, 0, 1878.33])),
        "surfaces[0].features[0].points[0][0]",
        ("finite number",),
    ),
    ("arm-nan-dh", _from_dict(_arm_with("dh", 3, "d", math.nan)), "arm.dh[3].d", ("finite number",)),
    ("arm-infinite-limit", _from_dict(_arm_with("limits", 0, "min", -math.inf)), "arm.limits[0].min", ("finite",)),
    ("energy-wrong-length", _from_dict(_set(("energy", "mean_speed"), [2.0, 1.5])), "energy.mean_speed", ("2 entries", "6")),
    (
        "paper-inertia-wrong-length",
        _from_dict(_set(("energy", "models", "paper", "inertia"), [0.5, 0.3])),
        "energy.models.paper",
        ("inertia has 2 entries", "6 joints"),
    ),
    (
        "paper-constant-in-the-core",
        _from_dict(_set(("energy", "friction"), 0.05)),
        "energy.friction",
        ("unknown key",),
    ),
    ("negative-seed", _from_dict(_set(("seed",), -1)), "seed", ("greater than or equal to 0",)),
    ("duplicate-key", _valid_text_with("seed: 2025\n", "seed: 2025\nseed: 7\n"), "seed", ("appears twice", "line 10")),
    (
        "duplicate-key-nested",
        _valid_text_with(CABINET_LINE, CABINET_LINE.replace("width: 650,", "width: 650, width: 700,")),
        "cabinet.width",
        ("key 'width' appears twice",),
    ),
    (
        "duplicate-key-in-list",
        _valid_text_with("points: [[0, 0, 354.58]]}", "points: [[0, 0, 354.58]], kind: gap}"),
        "surfaces[0].features[4].kind",
        ("appears twice",),
    ),
    *(
        (f"axis-tolerance-{value:g}", _from_dict(_facing(axis_tolerance=value)), "method_overrides.tev.axis_tolerance",
         ("axis tolerance", "greater than 0° and less than 90°"))
        for value in (0, -1, 90, 95)
    ),  # fmt: skip
    (
        "negative-standoff",
        _from_dict(_facing(standoff=-5)),
        "method_overrides.tev.standoff",
        ("standoff -5 mm puts the tool 5 mm inside the cabinet",),
    ),
    (
        "override-unused-method",
        _from_dict(_set(("method_overrides",), {"hfct": {"approach": "normal"}})),
        "method_overrides.hfct",
        ("does not use",),
    ),
    ("unknown-approach", _from_dict(_facing(approach="tilted")), "method_overrides.tev.approach", ("'free' or 'normal'",)),
    (
        "analytic-without-spherical-wrist",
        _from_dict(_analytic_on("dh", 3, "a", 12.5)),
        "arm.dh[3].a",
        ("solver 'analytic' declines", "no spherical wrist", "a4 = 0", "use 'lm'"),
    ),
    (
        "analytic-wrist-offset",
        _from_dict(_analytic_on("dh", 4, "d", 30)),
        "arm.dh[4].d",
        ("no spherical wrist", "d5 = 0"),
    ),
    ("unhashable-key", _from_text("name: x\n? [a, b]\n: 1\n"), None, ("YAML syntax error", "unhashable")),
    ("nested-too-deep", _from_text("name: " + "[" * 2000 + "]" * 2000 + "\n"), None, ("nests too deeply",)),
]


@pytest.mark.parametrize("command", ["validate", "run"])
@pytest.mark.parametrize(("make", "field", "reasons"), [c[1:] for c in CASES], ids=[c[0] for c in CASES])
def test_bad_mission_exits_2_with_one_line(tmp_path, command, make, field, reasons):
    path = make(tmp_path)
    assert_one_line_error(invoke(command, str(path)), str(path), field, reasons)


def test_the_valid_mission_is_valid():
    """The broken missions above differ from this one by the mutation alone."""
    mission = parse_mission(copy.deepcopy(VALID))
    assert isinstance(mission, Mission)
    assert [s.name for s in mission.surfaces] == ["front", "lateral", "back"]


def test_yaml_merge_keys_are_not_duplicates(tmp_path):
    text = MISSION.read_text(encoding="utf-8").replace(
        "  - solver: spline\n    settings: {samples_per_move: 200}",
        "  - solver: spline\n    settings: {<<: &spline {samples_per_move: 100}, samples_per_move: 200}",
    )
    assert "<<" in text
    path = tmp_path / "merge.yaml"
    path.write_text(text, encoding="utf-8")
    assert load_mission(path).pipeline[1].settings == {"samples_per_move": 200}


def test_error_text_is_one_line_even_when_file_and_field_hold_line_breaks():
    error = MissionError("bad\nthing  here", file="a\nb.yaml", field="x.y\r\nz")
    assert str(error) == "a b.yaml: x.y z: bad thing here"


def test_error_text_without_file_or_field_is_the_reason():
    with pytest.raises(MissionError) as caught:
        parse_mission(["not", "a", "mapping"])
    assert (caught.value.file, caught.value.field) == (None, None)
    assert str(caught.value) == "expected a mapping of mission fields, got list"


# ---------------------------------------------------------------- random mutations


def _locations(data: Any, loc: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
    """Every key path in ``data``, the root ``()`` included."""
    out = [loc]
    if isinstance(data, dict):
        for key, value in data.items():
            out += _locations(value, (*loc, key))
    elif isinstance(data, list):
        for i, value in enumerate(data):
            out += _locations(value, (*loc, i))
    return out


def _at(data: Any, loc: tuple[Any, ...]) -> Any:
    for part in loc:
        data = data[part]
    return data


SCALARS = st.one_of(
    st.none(),
    st.booleans(),
    st.text(max_size=8),
    st.integers(min_value=-(10**12), max_value=0),
    st.floats(max_value=0.0),
    st.floats(),
    st.sampled_from(["x", "y", "gap", "window", "lm", "spline", "ae"]),
)
VALUES = st.recursive(
    SCALARS,
    lambda inner: st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=6), inner, max_size=3),
    max_leaves=8,
)


@st.composite
def broken_missions(draw: st.DrawFn) -> dict[str, Any]:
    """The valid mission after 1 to 3 random mutations: delete a key path, retype a leaf, add an unknown key."""
    data = copy.deepcopy(VALID)
    for _ in range(draw(st.integers(min_value=1, max_value=3))):
        locations = _locations(data)
        action = draw(st.sampled_from(["delete", "retype", "add"]))
        if action == "delete" and len(locations) > 1:
            *parent, last = draw(st.sampled_from(locations[1:]))
            del _at(data, tuple(parent))[last]
        elif action == "retype":
            leaves = [loc for loc in locations[1:] if not isinstance(_at(data, loc), (dict, list))]
            if leaves:
                *parent, last = draw(st.sampled_from(leaves))
                old = _at(data, tuple(parent))[last]
                _at(data, tuple(parent))[last] = draw(VALUES.filter(lambda v, t=type(old): type(v) is not t))
        else:
            mappings = [loc for loc in locations if isinstance(_at(data, loc), dict)]
            where = _at(data, draw(st.sampled_from(mappings)))
            where[draw(st.text(min_size=1, max_size=8))] = draw(VALUES)
    return data


@pytest.mark.slow
@settings(max_examples=200, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
@given(broken_missions())
def test_parse_mission_returns_a_mission_or_raises_mission_error(data):
    try:
        mission = parse_mission(data)
    except MissionError as error:
        assert error.field, error
        assert len(str(error).splitlines()) == 1, str(error)
    else:
        assert isinstance(mission, Mission)
        cabinet = mission.cabinet
        assert min(cabinet.width, cabinet.depth, cabinet.height, mission.station_clearance) > 0
        points = [c for s in mission.surfaces for f in s.features for p in f.points for c in p]
        assert all(math.isfinite(v) for v in [cabinet.width, cabinet.depth, cabinet.height, *points])


@pytest.mark.slow
@settings(
    max_examples=40,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
)
@given(broken_missions())
def test_validate_cli_never_crashes_on_broken_missions(tmp_path, data):
    path = tmp_path / "fuzzed.yaml"  # rewritten for every example
    path.write_text(yaml.safe_dump(data, sort_keys=False, allow_unicode=True), encoding="utf-8")
    result = invoke("validate", str(path))
    assert result.exit_code in (0, EXIT_BAD_INPUT), result.output
    assert "Traceback" not in result.output
    if result.exit_code == 0:
        assert result.exception is None
        assert result.stderr == ""
        assert f"{path}: ok: " in result.stdout
    else:
        assert isinstance(result.exception, SystemExit), result.exception
        lines = result.stderr.splitlines()
        assert len(lines) == 1 and lines[0].startswith(f"error: {path}: "), result.stderr
