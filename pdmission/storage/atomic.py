"""Atomic file writes: a reader sees the old file or the new one, never half of one.

A write keeps what it replaces as it was, besides the content: an existing file keeps its mode (a new
one follows the umask, as ``open`` would make it), a symbolic link is written through to its target
(the link stays a link), and a device, pipe, socket or folder is never replaced. The folder it goes in
must exist: a missing one is the caller's mistake, told as an :class:`OSError` naming the path, not
created silently (owners of their own folders, such as a cache, create them first). See
``docs/robustness.md``.
"""

from __future__ import annotations

import errno
import os
import stat
import tempfile
from pathlib import Path


def _umask() -> int:
    """The process's umask (reading it means setting it; it is set straight back)."""
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def writable_target(path: str | Path) -> Path:
    """The file a write to ``path`` replaces (a symbolic link's target), checked before anything is written: its
    folder exists and it is a regular file or nothing yet; otherwise an :class:`OSError` naming ``path``."""
    path = Path(path)
    target = Path(os.path.realpath(path))
    if not target.parent.is_dir():
        what = "is not a folder" if target.parent.exists() else "does not exist"
        code = errno.ENOTDIR if target.parent.exists() else errno.ENOENT
        raise OSError(code, f"its folder {target.parent} {what}", str(path))
    try:
        mode = target.stat().st_mode
    except FileNotFoundError:
        return target
    if stat.S_ISDIR(mode):
        raise IsADirectoryError(errno.EISDIR, "it is a folder, not a file", str(path))
    if not stat.S_ISREG(mode):
        raise OSError(errno.EINVAL, "it is a device, pipe or socket, not a regular file; it is not replaced", str(path))
    return target


def write_atomic(path: str | Path, data: str | bytes) -> None:
    """Write ``data`` to ``path`` through a temporary file in the same folder and an atomic rename."""
    target = writable_target(path)
    raw = data.encode("utf-8") if isinstance(data, str) else data
    try:
        mode = stat.S_IMODE(target.stat().st_mode)
    except FileNotFoundError:
        mode = 0o666 & ~_umask()
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent)
    try:
        with os.fdopen(fd, "wb") as handle:
            handle.write(raw)
            handle.flush()
            os.fchmod(handle.fileno(), mode)
            os.fsync(handle.fileno())
        os.replace(tmp, target)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def make_folder(path: str | Path) -> Path:
    """``path`` as a folder a command writes into, made with its parents if missing; an :class:`OSError` naming
    it if it is a file."""
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise NotADirectoryError(errno.ENOTDIR, "it is a file, not a folder", str(path))
    path.mkdir(parents=True, exist_ok=True)
    return path
