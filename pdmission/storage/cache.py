"""The model cache: trained solvers kept on disk, keyed by everything that decides what they learned.

A key is a digest of the arm, the solver's name and settings, the seed, the device and the solver's
format version, so a model trained for another arm or other settings is never reused. Entries are
written atomically; reading never raises: a missing entry is ``None``, and a solver that cannot parse
what it gets back retrains and overwrites it.
"""

from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path
from typing import Any

from .atomic import make_folder, write_atomic

CACHE_ENV = "PDMISSION_CACHE"


SOURCES = (CACHE_ENV, "XDG_CACHE_HOME", "~/.cache")
"""Where the default cache folder comes from, first set first, as errors about it name it."""


def default_cache_dir() -> Path:
    """``$PDMISSION_CACHE``, else ``$XDG_CACHE_HOME/pdmission``, else ``~/.cache/pdmission``."""
    if os.environ.get(CACHE_ENV):
        return Path(os.environ[CACHE_ENV])
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base) / "pdmission"


def default_cache_source() -> str:
    """Which of :data:`SOURCES` :func:`default_cache_dir` took its folder from."""
    return next((name for name in SOURCES[:2] if os.environ.get(name)), SOURCES[2])


def cache_key(**parts: Any) -> str:
    """A stable digest of JSON-able parts (pydantic models are dumped first)."""
    plain = {name: value.model_dump(mode="json") if hasattr(value, "model_dump") else value for name, value in parts.items()}
    text = json.dumps(plain, sort_keys=True, separators=(",", ":"), default=str, allow_nan=False)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()[:24]


class ModelCache:
    """A folder of trained models, one file per key."""

    def __init__(self, directory: str | Path) -> None:
        self.directory = Path(directory)

    def path(self, solver: str, key: str) -> Path:
        return self.directory / f"{solver}-{key}.pt"

    def load(self, solver: str, key: str) -> bytes | None:
        """The stored bytes, or None when there are none (or the file cannot be read)."""
        try:
            return self.path(solver, key).read_bytes()
        except OSError:
            return None

    def store(self, solver: str, key: str, data: bytes) -> Path:
        path = self.path(solver, key)
        make_folder(self.directory)
        write_atomic(path, data)
        return path
