"""Plain helpers the test modules share (fixtures live in ``conftest.py``): paths, the command line run
in process with every installed plugin, the one-line bad-input check, and a quick line-up."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml
from typer.testing import CliRunner

from pdmission.cli import app
from pdmission.errors import EXIT_BAD_INPUT

ROOT = Path(__file__).resolve().parents[1]
KYN28A = ROOT / "missions" / "kyn28a-paper.yaml"
KYN28A_NORMAL = ROOT / "missions" / "kyn28a-normal.yaml"


def uhf_front_windows() -> dict[str, Any]:
    """The paper's plan cut to UHF on the front windows, as plain data: a small mission that plans in a second."""
    data = yaml.safe_load(KYN28A.read_text(encoding="utf-8"))
    data["methods"] = ["uhf"]
    data["surfaces"] = data["surfaces"][:1]
    data["surfaces"][0]["features"] = [f for f in data["surfaces"][0]["features"] if f["kind"] == "window"]
    return data
ALL_PLUGINS = {"PDMISSION_LOAD_PLUGINS": None}
"""CliRunner environment: unset the plugin filter, so every installed plugin loads."""


def invoke(*args: str):
    """Run the command line in process with every installed plugin loaded."""
    return CliRunner().invoke(app, list(args), env=ALL_PLUGINS)


def assert_one_line_error(result, file: str, field: str | None, reasons: tuple[str, ...]) -> str:
    """Exit 2, nothing on stdout, one ``error: FILE: FIELD: REASON`` line on stderr, no traceback."""
    assert result.exit_code == EXIT_BAD_INPUT, result.output
    assert isinstance(result.exception, SystemExit), result.exception
    assert "Traceback" not in result.output
    assert result.stdout == ""
    lines = result.stderr.splitlines()
    assert len(lines) == 1, result.stderr
    line = lines[0]
    prefix = f"error: {file}: " + (f"{field}: " if field else "")
    assert line.startswith(prefix), line
    for reason in reasons:
        assert reason in line[len(prefix) :], line
    return line


def kyn28a_data() -> dict[str, Any]:
    """A fresh parse of ``missions/kyn28a-paper.yaml`` as plain data, the caller's to change."""
    return yaml.safe_load(KYN28A.read_text(encoding="utf-8"))


def small_lineup(positions: list[float], surfaces: tuple[str, ...] = ("front",)) -> dict[str, Any]:
    """A quick line-up: KYN28A-12 cabinets at ``positions``, UHF only, on the named surfaces, few restarts."""
    kyn28a = kyn28a_data()
    data = {k: v for k, v in kyn28a.items() if k not in ("cabinet", "surfaces")}
    data["methods"] = ["uhf"]
    data["pipeline"][0]["settings"]["restarts"] = 8
    data["lineup"] = {
        "travel_energy_per_metre": 50.0,
        "cabinet_types": {
            "kyn28a": {
                "cabinet": kyn28a["cabinet"],
                "surfaces": [s for s in kyn28a["surfaces"] if s["name"] in surfaces],
            }
        },
        "cabinets": [{"name": f"Q{i + 1}", "type": "kyn28a", "position": p} for i, p in enumerate(positions)],
    }
    return data


FITTING_CHASSIS = {"length": 600, "width": 500, "height": 300, "offset": -250}
"""A chassis that fits ``missions/kyn28a-normal.yaml``'s stations, some of which stand closer to the panel (100 mm)
than the default chassis allows: its front edge 50 mm ahead of the base axis. Until that mission's stations are
placed again with the chassis checked, tests that plan it declare this one."""


def kyn28a_normal_data() -> dict[str, Any]:
    """A fresh parse of ``missions/kyn28a-normal.yaml`` as plain data, with :data:`FITTING_CHASSIS`."""
    data = yaml.safe_load(KYN28A_NORMAL.read_text(encoding="utf-8"))
    data["chassis"] = dict(FITTING_CHASSIS)
    return data


def kyn28a_normal():
    """``missions/kyn28a-normal.yaml`` as a mission, with :data:`FITTING_CHASSIS`."""
    from pdmission.model.loader import parse_mission

    return parse_mission(kyn28a_normal_data(), KYN28A_NORMAL.parent)


def kyn28a_normal_file(folder: Path) -> Path:
    """``missions/kyn28a-normal.yaml`` with :data:`FITTING_CHASSIS`, written into ``folder``."""
    path = folder / "kyn28a-normal.yaml"
    path.write_text(yaml.safe_dump(kyn28a_normal_data(), sort_keys=False), encoding="utf-8")
    return path
