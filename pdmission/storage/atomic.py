"""Atomic file writes: a reader sees the old file or the new one, never half of one.

A write keeps what it replaces as it was, besides the content: an existing file keeps its mode (a new
one follows the umask, as ``open`` would make it), a symbolic link is written through to its target
(the link stays a link), and a device, pipe, socket or folder is never replaced. The temporary is named
``.NAME.PID.XXXXXXXX.tmp``; one that a killed process left beside the file is removed by the next write.
The folder it goes in
must exist: a missing one is the caller's mistake, told as an :class:`OSError` naming the path, not
created silently (owners of their own folders, such as a cache, create them first). See
``docs/robustness.md``.
"""

from __future__ import annotations

import contextlib
import errno
import os
import re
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
    remove_stale_temporaries(target)
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.{os.getpid()}.", suffix=".tmp", dir=target.parent)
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


def remove_stale_temporaries(target: Path) -> list[Path]:
    """Remove the temporaries that writes of ``target`` left behind when their process was killed (``kill -9``
    between the temporary and the rename): ``.NAME.PID.XXXXXXXX.tmp`` of a process that no longer runs. One of a
    process still running (another write of the same file going on) is left alone. Returns what was removed."""
    pattern = re.compile(rf"\.{re.escape(target.name)}\.(\d+)\.[A-Za-z0-9_]+\.tmp")
    removed = []
    try:
        names = os.listdir(target.parent)
    except OSError:
        return removed
    for name in names:
        match = pattern.fullmatch(name)
        if match and not _running(int(match.group(1))):
            with contextlib.suppress(OSError):  # another write removed it first, or it is not ours to remove
                (target.parent / name).unlink()
                removed.append(target.parent / name)
    return removed


def _running(pid: int) -> bool:
    """Whether a process ``pid`` runs on this machine (one of another user's counts as running)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except (PermissionError, OverflowError, ValueError):
        return True
    return True


def make_folder(path: str | Path) -> Path:
    """``path`` as a folder a command writes into, made with its parents if missing; an :class:`OSError` naming
    it if it is a file."""
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise NotADirectoryError(errno.ENOTDIR, "it is a file, not a folder", str(path))
    path.mkdir(parents=True, exist_ok=True)
    return path
