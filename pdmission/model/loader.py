"""Reading mission files: YAML as plain data (duplicate keys and tags refused), then a :class:`Mission` or a
:class:`Lineup`; every problem becomes one :class:`~pdmission.errors.MissionError` naming the file.

A file over :data:`MAX_MISSION_BYTES`, or one that holds more than :data:`MAX_NODES` values, is refused
before it is read as a mission, so that no file takes long to reject (see ``docs/robustness.md``)."""

from __future__ import annotations

import re
from collections.abc import Hashable
from pathlib import Path
from typing import Any

import yaml
from pydantic import ValidationError

from ..errors import MissionError
from .field_errors import field_path, from_validation
from .lineup import Lineup, parse_lineup
from .mission import Mission, check_geometry
from .urdf import expand as expand_urdf


MAX_MISSION_BYTES = 1_000_000
"""The largest mission file read, bytes (a cabinet's mission is a few kB, a line-up of 20 cabinets 10 kB)."""
MAX_NODES = 50_000
"""The most YAML values (scalars, lists and maps) a mission file may hold."""
MAX_DEPTH = 64
"""The deepest a mission file's lists and maps may nest (a mission needs 6 levels)."""
PLAIN_TAGS = frozenset(
    f"tag:yaml.org,2002:{name}" for name in ("str", "int", "float", "bool", "null", "seq", "map", "merge")
)
"""The tags of plain data; any other (``!!set``, ``!!binary``, ``!!timestamp``, a Python tag) is refused."""

CONTROL = re.compile("[\x00-\x08\x0b\x0c\x0e-\x1f\x7f]")
"""The control characters no value may hold (a NUL, an escape sequence); tab and line breaks are text."""

_BaseLoader: type = getattr(yaml, "CSafeLoader", yaml.SafeLoader)  # libyaml's parser where installed: 5-10× faster


class _UniqueKeyLoader(_BaseLoader):  # type: ignore[misc, valid-type]
    """A safe YAML loader of plain data: it rejects a key given twice in one mapping instead of keeping the
    last, and any tag but the plain ones; an unquoted date stays a string."""

    yaml_implicit_resolvers = {
        first: [(tag, regexp) for tag, regexp in resolvers if tag != "tag:yaml.org,2002:timestamp"]
        for first, resolvers in yaml.SafeLoader.yaml_implicit_resolvers.items()
    }

    def construct_document(self, node: yaml.Node) -> Any:
        self._locations = _node_locations(node)
        _check_plain(node, self._locations)
        return super().construct_document(node)

    def construct_mapping(self, node: yaml.MappingNode, deep: bool = False) -> dict[Any, Any]:
        seen: set[Any] = set()
        for key_node, _ in node.value:
            if key_node.tag == "tag:yaml.org,2002:merge":
                continue  # '<<' merges another mapping; SafeConstructor flattens it
            key = self.construct_object(key_node, deep=deep)
            if not isinstance(key, Hashable):
                continue  # SafeConstructor rejects it as an unhashable key
            if key in seen:
                mark = key_node.start_mark
                raise MissionError(
                    f"line {mark.line + 1}, column {mark.column + 1}: key '{key}' appears twice",
                    field=field_path((*self._locations.get(id(node), ()), key_node.value)),
                )
            seen.add(key)
        return super().construct_mapping(node, deep=deep)


def _node_locations(root: yaml.Node) -> dict[int, tuple[Any, ...]]:
    """The keys and indices that lead to each node of a composed YAML document, by node id."""
    locations: dict[int, tuple[Any, ...]] = {}
    stack: list[tuple[yaml.Node, tuple[Any, ...]]] = [(root, ())]
    while stack:
        node, loc = stack.pop()
        if id(node) in locations:
            continue  # an alias: keep the first place it was reached
        locations[id(node)] = loc
        if isinstance(node, yaml.MappingNode):
            stack += [(value, (*loc, key.value)) for key, value in node.value]
        elif isinstance(node, yaml.SequenceNode):
            stack += [(item, (*loc, i)) for i, item in enumerate(node.value)]
    return locations


def _check_plain(root: yaml.Node, locations: dict[int, tuple[Any, ...]]) -> None:
    """Every node of the document carries a plain-data tag, nests at most :data:`MAX_DEPTH` deep and holds no
    :data:`CONTROL` character, or a :class:`MissionError` names the first that does not."""
    stack = [root]
    seen: set[int] = set()
    while stack:
        node = stack.pop()
        if id(node) in seen:
            continue
        seen.add(id(node))
        if len(locations.get(id(node), ())) > MAX_DEPTH:
            raise MissionError(f"YAML nests too deeply to read (more than {MAX_DEPTH} levels)")
        if node.tag not in PLAIN_TAGS:
            mark = node.start_mark
            raise MissionError(
                f"line {mark.line + 1}, column {mark.column + 1}: tag {node.tag.replace('tag:yaml.org,2002:', '!!')} "
                "is not plain data (use plain scalars, lists and mappings)",
                field=field_path(locations.get(id(node), ())) or None,
            )
        if isinstance(node, yaml.MappingNode):
            stack += [part for pair in node.value for part in pair]
        elif isinstance(node, yaml.SequenceNode):
            stack += node.value
        elif CONTROL.search(node.value):
            mark = node.start_mark
            raise MissionError(
                f"line {mark.line + 1}, column {mark.column + 1}: holds the control character "
                f"U+{ord(CONTROL.search(node.value).group()):04X}; names and text may not",
                field=field_path(locations.get(id(node), ())) or None,
            )


def _check_count(text: str, file: str) -> None:
    """A file holding too many values to be a mission: refused while it is parsed, before it is composed."""
    events = 0
    try:
        for event in yaml.parse(text, Loader=_BaseLoader):
            events += isinstance(event, yaml.NodeEvent)
            if events > MAX_NODES:
                mark = event.start_mark
                raise MissionError(
                    f"holds more than {MAX_NODES:,} values (line {mark.line + 1}); a mission file may hold at most that",
                    file=file,
                )
    except yaml.YAMLError:
        return  # the full read below reports the syntax error with its place


def parse_mission(data: Any, folder: str | Path | None = None) -> Mission:
    """Validate already-parsed mission data; raises :class:`MissionError` without a file name. An arm read
    from a URDF (``arm.urdf``) is read here, its path relative to ``folder`` (else the working folder)."""
    if not isinstance(data, dict):
        raise MissionError(f"expected a mapping of mission fields, got {type(data).__name__}")
    data = expand_urdf(data, Path(folder) if folder is not None else None)
    try:
        mission = Mission.model_validate(data)
    except ValidationError as exc:
        raise from_validation(exc, Mission) from None
    check_geometry(mission)
    return mission


def load_mission(path: str | Path) -> Mission:
    """Read and validate a mission file; every problem becomes one :class:`MissionError`."""
    data = read_mission_data(path)
    if isinstance(data, dict) and "lineup" in data:
        raise MissionError("this is a line-up; this command takes one cabinet's mission", file=str(path), field="lineup")
    try:
        return parse_mission(data, Path(path).parent)
    except MissionError as exc:
        raise exc.with_file(str(path)) from None


def read_mission_data(path: str | Path) -> Any:
    """A mission file's YAML as plain data, not yet validated; a file that cannot be read raises :class:`MissionError`."""
    file = str(path)
    try:
        with Path(path).open("rb") as handle:
            raw = handle.read(MAX_MISSION_BYTES + 1)  # never more, whatever the file (even /dev/zero)
        if len(raw) > MAX_MISSION_BYTES:
            raise MissionError(f"is larger than {MAX_MISSION_BYTES:,} bytes, the most a mission file may hold", file=file)
        text = raw.decode("utf-8")
    except FileNotFoundError:
        raise MissionError("no such file", file=file) from None
    except IsADirectoryError:
        raise MissionError("is a directory, not a mission file", file=file) from None
    except (OSError, UnicodeDecodeError) as exc:
        raise MissionError(f"cannot be read: {exc}", file=file) from None
    if not text.strip():
        raise MissionError("the file is empty", file=file)
    _check_count(text, file)
    try:
        data = yaml.load(text, Loader=_UniqueKeyLoader)  # noqa: S506 - a SafeLoader subclass
    except MissionError as exc:
        raise exc.with_file(file) from None
    except yaml.YAMLError as exc:
        if "maximum nesting depth" in str(getattr(exc, "problem", "")):  # libyaml's own limit (PyYAML ≥ 6.0.2)
            raise MissionError("YAML nests too deeply to read", file=file) from None
        raise MissionError(_yaml_reason(exc), file=file) from None
    except RecursionError:
        raise MissionError("YAML nests too deeply to read", file=file) from None
    if data is None:
        raise MissionError("the file holds no mission (only comments or blank lines)", file=file)
    return data


def _yaml_reason(exc: yaml.YAMLError) -> str:
    mark = getattr(exc, "problem_mark", None)
    problem = getattr(exc, "problem", None) or str(exc)
    where = f"line {mark.line + 1}, column {mark.column + 1}: " if mark is not None else ""
    return f"YAML syntax error: {where}{problem}"


def load_plan(path: str | Path) -> Mission | Lineup:
    """A mission file, read as a single-cabinet :class:`Mission` or, if it has ``lineup``, a :class:`Lineup`."""
    data = read_mission_data(path)
    try:
        return parse_lineup(data) if isinstance(data, dict) and "lineup" in data else parse_mission(data, Path(path).parent)
    except MissionError as exc:
        raise exc.with_file(str(path)) from None
