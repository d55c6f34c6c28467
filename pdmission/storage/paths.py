"""Outputs that would replace an input: a command refuses them before any work, so that no input file is lost.

A report, a viewer page, an export or a mission written with its stations goes where the command line says;
when that path is (or resolves to, through symbolic links or as a hard link) the mission file, a line-up's
file or the URDF an arm is read from, writing it would replace the input with the output.
"""

from __future__ import annotations

import os
from collections.abc import Iterable
from pathlib import Path

from ..errors import MissionError


def same_file(a: str | Path, b: str | Path) -> bool:
    """Whether ``a`` and ``b`` name one file: the same path once links are resolved, or one inode."""
    if os.path.realpath(a) == os.path.realpath(b):
        return True
    try:
        return os.path.samefile(a, b)
    except OSError:  # either is missing (a new output) or unreadable: not the same existing file
        return False


def refuse_inputs(output: str | Path | None, option: str, inputs: Iterable[str | Path]) -> None:
    """A :class:`MissionError` at ``option`` if ``output`` would replace one of ``inputs``."""
    if not output:
        return
    for source in inputs:
        if same_file(output, source):
            raise MissionError(
                f"{output} is the input file {source}; writing there would replace it (choose another path)",
                field=option,
            )


def mission_inputs(mission_file: str | Path, urdfs: Iterable[str | None]) -> list[Path]:
    """The files a mission is read from: the mission (or line-up) file and each arm's URDF (a relative one taken both
    from the mission's folder and from the working folder, so that neither is missed)."""
    folder = Path(mission_file).parent
    named = [Path(u) for u in dict.fromkeys(urdfs) if u]
    return [Path(mission_file), *named, *(folder / u for u in named if not u.is_absolute())]
