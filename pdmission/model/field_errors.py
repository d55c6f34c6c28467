"""pydantic's validation errors as one :class:`~pdmission.errors.MissionError`: field path, reason, allowed keys."""

from __future__ import annotations

import types
import typing
from typing import Any

from pydantic import BaseModel, ValidationError

from ..errors import MissionError


def field_path(loc: tuple[Any, ...]) -> str:
    """``('surfaces', 0, 'plane')`` → ``surfaces[0].plane``."""
    out = ""
    for part in loc:
        out += f"[{part}]" if isinstance(part, int) else (f".{part}" if out else str(part))
    return out


def from_validation(exc: ValidationError, root: type[BaseModel]) -> MissionError:
    """The first problem pydantic found, as one MissionError; ``root`` is the model validated (for allowed keys)."""
    errors = exc.errors(include_url=False)
    first = errors[0]
    loc = tuple(first["loc"])
    if first["type"] == "extra_forbidden":
        allowed = _allowed_keys(loc[:-1], root)
        reason = "unknown key" + (f" (allowed: {', '.join(allowed)})" if allowed else "")
    elif first["type"] == "missing":
        reason = "missing field"
    else:
        reason = first["msg"].removeprefix("Value error, ")
    if len(errors) > 1:
        reason += f" (and {len(errors) - 1} more problem{'s' if len(errors) > 2 else ''})"
    return MissionError(reason, field=field_path(loc) or "(top level)")


def _allowed_keys(loc: tuple[Any, ...], root: type[BaseModel]) -> list[str]:
    """The field names of the model found at ``loc`` inside ``root``, for 'unknown key' errors."""
    model: Any = root
    keyed = False  # the previous field was a mapping, so this part is one of its keys
    for part in loc:
        if isinstance(part, int) or keyed:
            keyed = False
            continue
        if not (isinstance(model, type) and issubclass(model, BaseModel)) or part not in model.model_fields:
            return []
        annotation = model.model_fields[part].annotation
        keyed = typing.get_origin(annotation) is dict
        model = _model_in(annotation)
    if isinstance(model, type) and issubclass(model, BaseModel):
        return list(model.model_fields)
    return []


def _model_in(annotation: Any) -> Any:
    """The first pydantic model inside an annotation such as ``list[Surface]``, ``Station | None`` or a dict's values."""
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return annotation
    if typing.get_origin(annotation) in (list, tuple, dict, typing.Union, types.UnionType):
        for arg in typing.get_args(annotation):
            found = _model_in(arg)
            if found is not None:
                return found
    return None
