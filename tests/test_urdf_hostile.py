"""Hostile URDFs: whatever a URDF holds (a loop, a link with two parents, a non-finite or zero number, an entity,
deep nesting, a file too large, garbage), ``validate`` ends at once with exit 2 in one line naming ``arm.urdf``
(or the link it is about), and no third-party line on stderr."""

from __future__ import annotations

import re
import subprocess
import sys
import tempfile
from pathlib import Path

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from typer.testing import CliRunner

from pdmission.cli import app
from pdmission.model.urdf_xml import MAX_URDF_BYTES, MAX_URDF_DEPTH

ROOT = Path(__file__).resolve().parents[1]
UR5E = (ROOT / "arms" / "ur5e.urdf").read_text(encoding="utf-8")
DEMO = ROOT / "missions" / "ur5e-demo.yaml"
LINKS = ["base_link", "shoulder_link", "upper_arm_link", "forearm_link", "wrist_1_link", "wrist_2_link", "wrist_3_link"]
JOINTS = ["shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint", "wrist_2_joint", "wrist_3_joint"]
HOSTILE_NUMBERS = ["nan", "inf", "-inf", "1e308", "-1e308", "1e7", "NaN", "x", ""]


def _extra_joint(parent: str, child: str) -> str:
    return (
        f'<joint name="extra" type="revolute"><parent link="{parent}"/><child link="{child}"/>'
        '<origin xyz="0 0 0.1" rpy="0 0 0"/><axis xyz="0 0 1"/></joint></robot>'
    )


def _reparented(first_parent: str) -> str:
    """The UR5e with its first joint hung from ``first_parent``: a loop that misses base_link."""
    first = '<parent link="base_link"/><child link="shoulder_link"/>'
    return UR5E.replace(first, first.replace("base_link", first_parent))


def _joint_attribute(joint: str, element: str, key: str, value: str) -> str:
    """The UR5e with ``element``'s ``key`` of ``joint`` set to ``value`` (it has one to set)."""
    head, _, tail = UR5E.partition(f'<joint name="{joint}"')
    body, end, rest = tail.partition("</joint>")
    body, count = re.subn(rf'(<{element}\b[^>]*?\s{key}=")[^"]*(")', lambda m: m.group(1) + value + m.group(2), body)
    assert count == 1, (joint, element, key)
    return f'{head}<joint name="{joint}"{body}{end}{rest}'


def _nested(depth: int) -> str:
    return UR5E.replace('<link name="tool0"/>', '<link name="tool0">' + "<a>" * depth + "</a>" * depth + "</link>")


def _doctype(declarations: str, use: str = "") -> str:
    declared = UR5E.replace("<robot ", f"<!DOCTYPE robot [{declarations}]>\n<robot ", 1)
    return declared.replace('name="ur5e"', f'name="ur5e{use}"', 1)


LAUGHS = '<!ENTITY a "lol">' + "".join(f'<!ENTITY {chr(98 + i)} "{("&" + chr(97 + i) + ";") * 10}">' for i in range(9))
HOSTILE = st.one_of(
    st.sampled_from(LINKS[1:]).map(_reparented),
    st.sampled_from(LINKS[1:]).map(lambda link: UR5E.replace("</robot>", _extra_joint(link, "base_link"))),
    st.tuples(st.sampled_from(LINKS), st.sampled_from(LINKS[1:] + ["tool0"])).map(
        lambda pair: UR5E.replace("</robot>", _extra_joint(*pair))
    ),
    st.tuples(
        st.sampled_from(JOINTS),
        st.sampled_from([("origin", "xyz"), ("origin", "rpy"), ("axis", "xyz")]),
        st.tuples(st.sampled_from(HOSTILE_NUMBERS), st.sampled_from(["0", "1"])).map(lambda p: f"{p[0]} 0 {p[1]}"),
    ).map(lambda t: _joint_attribute(t[0], *t[1], t[2])),
    st.builds(_joint_attribute, st.sampled_from(JOINTS), st.just("axis"), st.just("xyz"), st.just("0 0 0")),
    st.builds(
        _joint_attribute, st.sampled_from(JOINTS), st.just("limit"),
        st.sampled_from(["lower", "upper", "velocity", "effort"]), st.sampled_from(HOSTILE_NUMBERS),
    ),  # fmt: skip
    st.just(_doctype('<!ENTITY x SYSTEM "file:///etc/passwd">', "&x;")),
    st.just(_doctype(LAUGHS, "&j;")),
    st.just(_doctype('<!ENTITY % p SYSTEM "http://example.invalid/p.dtd"> %p;')),
    st.just(UR5E.replace('name="ur5e"', 'name="ur5e&undefined;"', 1)),
    st.integers(MAX_URDF_DEPTH, 400).map(_nested),
    st.integers(1, len(UR5E.rstrip()) - 1).map(lambda cut: UR5E[:cut]),  # a cut inside the document, not its last newline
    st.sampled_from(["", "   ", "not xml at all", "root:x:0:0:root:/root:/bin/bash\n", "<robot", "<other/>"]),
)


def _mission(folder: Path, urdf: Path) -> Path:
    data = yaml.safe_load(DEMO.read_text(encoding="utf-8"))
    data["arm"]["urdf"] = str(urdf)
    file = folder / "mission.yaml"
    file.write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
    return file


def _refused_in_one_line(result) -> None:
    assert isinstance(result.exception, (SystemExit, type(None))), repr(result.exception)
    assert result.exit_code == 2, (result.exit_code, result.output)
    assert len(result.stderr.splitlines()) == 1, result.stderr
    assert re.search(r": arm\.(urdf|tip_link|base_link): ", result.stderr), result.stderr


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(text=HOSTILE)
def test_a_hostile_urdf_is_bad_input_in_one_line(text):
    with tempfile.TemporaryDirectory() as folder:
        urdf = Path(folder) / "arm.urdf"
        urdf.write_text(text, encoding="utf-8")
        _refused_in_one_line(CliRunner().invoke(app, ["validate", str(_mission(Path(folder), urdf))]))


@pytest.mark.parametrize(
    "text, reason",
    [
        (_reparented("wrist_2_link"), "form a loop"),
        (UR5E.replace("</robot>", _extra_joint("wrist_3_link", "base_link")), "form a loop"),
        (UR5E.replace("</robot>", _extra_joint("base_link", "forearm_link")), "the child of two joints"),
        (_joint_attribute("elbow_joint", "axis", "xyz", "0 0 0"), "the zero vector"),
        (_joint_attribute("elbow_joint", "origin", "rpy", "inf 0 0"), "finite numbers"),
        (_doctype('<!ENTITY x SYSTEM "file:///etc/passwd">', "&x;"), "DOCTYPE"),
        (_nested(300), "nest more than"),
        (UR5E.replace('name="ur5e"', 'name="ur5e&nope;"', 1), "undefined entity"),
        (UR5E.replace('<mass value="8.058"/>', '<mass value="-8"/>'), "inertial mass -8 is negative"),
        (UR5E.replace('ixx="0.129801" ixy="0"', 'ixx="0.129801" ixy="5"'), "not positive semi-definite"),
        (_joint_attribute("elbow_joint", "limit", "effort", "-150"), "limit effort -150 is negative"),
        (UR5E.replace('<cylinder radius="0.065"', '<cylinder radius="-0.065"'), "negative size"),
        (UR5E.replace('<cylinder radius="0.065" length="0.425"/>', "<mesh/>"), "names no filename"),
    ],
    ids=["loop-off-base", "loop-through-base", "two-parents", "zero-axis", "inf-rpy", "entity", "depth", "undefined",
         "negative-mass", "indefinite-inertia", "negative-effort", "negative-radius", "mesh-without-file"],
)
def test_each_kind_of_hostile_urdf_says_why(tmp_path, text, reason):
    urdf = tmp_path / "arm.urdf"
    urdf.write_text(text, encoding="utf-8")
    result = CliRunner().invoke(app, ["validate", str(_mission(tmp_path, urdf))])
    _refused_in_one_line(result)
    assert reason in result.stderr


def test_a_loop_ends_validate_at_once_in_a_fresh_process_with_no_third_party_line(tmp_path):
    urdf = tmp_path / "arm.urdf"
    urdf.write_text(_reparented("forearm_link") + "\n<!-- trailing -->", encoding="utf-8")
    done = subprocess.run(
        [sys.executable, "-m", "pdmission", "validate", str(_mission(tmp_path, urdf))],
        capture_output=True, text=True, cwd=ROOT, timeout=120,
    )  # fmt: skip
    assert done.returncode == 2 and done.stderr.startswith("error: "), done.stderr
    assert len(done.stderr.splitlines()) == 1 and "form a loop" in done.stderr, done.stderr


def test_malformed_xml_is_one_line_with_no_parser_log(tmp_path):
    urdf = tmp_path / "arm.urdf"
    urdf.write_text(UR5E[: len(UR5E) // 2], encoding="utf-8")
    done = subprocess.run(
        [sys.executable, "-m", "pdmission", "validate", str(_mission(tmp_path, urdf))],
        capture_output=True, text=True, cwd=ROOT, timeout=120,
    )  # fmt: skip
    assert done.returncode == 2 and len(done.stderr.splitlines()) == 1, done.stderr
    assert "not well-formed XML: line" in done.stderr


def test_a_urdf_over_the_size_limit_is_refused_before_it_is_parsed(tmp_path):
    urdf = tmp_path / "arm.urdf"
    urdf.write_text(UR5E.replace("</robot>", "<!--" + "x" * MAX_URDF_BYTES + "--></robot>"), encoding="utf-8")
    result = CliRunner().invoke(app, ["validate", str(_mission(tmp_path, urdf))])
    _refused_in_one_line(result)
    assert f"larger than {MAX_URDF_BYTES:,} bytes" in result.stderr


def test_a_urdf_path_that_is_a_folder_is_told_so(tmp_path):
    (tmp_path / "arm.urdf").mkdir()
    result = CliRunner().invoke(app, ["validate", str(_mission(tmp_path, tmp_path / "arm.urdf"))])
    _refused_in_one_line(result)
    assert "is a folder, not a file" in result.stderr


def test_the_ur5e_still_reads():
    result = CliRunner().invoke(app, ["validate", str(DEMO)])
    assert result.exit_code == 0, result.output
