"""Ctrl-C as a terminal sends it, to the whole process group: exit 130, one line, no traceback from any process
(the command, a Dask nanny or worker), and nothing left running (docs/robustness.md)."""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from pdmission.errors import EXIT_INTERRUPTED

ROOT = Path(__file__).resolve().parents[1]
TERMINAL_CODES = re.compile(r"\x1b\[[0-9;?]*[A-Za-z]")
MISSION = ROOT / "missions" / "kyn28a-paper.yaml"


def _group(pgid: int) -> list[int]:
    """The processes still alive in a process group."""
    found = subprocess.run(["pgrep", "-g", str(pgid)], capture_output=True, text=True).stdout.split()
    return [int(pid) for pid in found]


def interrupt(
    args: list[str], processes: int = 1, settle: float = 1.0, timeout: float = 120.0, ready: str | None = None
) -> subprocess.CompletedProcess:
    """Start ``pdmission ARGS`` in its own process group, wait until the group holds ``processes`` processes (the
    command and its workers) and, given ``ready``, until stderr shows that text (rich draws its progress bars into
    the pipe as into a terminal, so a bar's name says the command is at work, however slow its start-up on a loaded
    machine), then ``settle`` seconds more; send SIGINT to the group as a terminal's Ctrl-C does, and return how it
    ended."""
    env = {k: v for k, v in os.environ.items() if k != "PDMISSION_LOAD_PLUGINS"}
    if ready is not None:
        env |= {"TTY_INTERACTIVE": "1", "TTY_COMPATIBLE": "1"}
    child = subprocess.Popen([sys.executable, "-m", "pdmission", *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                             cwd=ROOT, env=env, start_new_session=True)  # fmt: skip
    streams = {"stdout": bytearray(), "stderr": bytearray()}

    def drain(name: str) -> None:
        pipe = getattr(child, name)
        while chunk := pipe.read1(65536):
            streams[name].extend(chunk)

    readers = [threading.Thread(target=drain, args=(name,), daemon=True) for name in streams]
    for reader in readers:
        reader.start()

    def started() -> bool:
        shown = ready is None or ready.encode() in streams["stderr"]
        return shown and len(_group(child.pid)) >= processes

    deadline = time.monotonic() + timeout
    while not started() and child.poll() is None and time.monotonic() < deadline:
        time.sleep(0.2)
    assert started(), f"never ready to be interrupted: {bytes(streams['stderr']).decode(errors='replace')}"
    time.sleep(settle)
    assert child.poll() is None, "finished before it could be interrupted"
    os.killpg(child.pid, signal.SIGINT)
    child.wait(timeout=timeout)
    for reader in readers:
        reader.join(timeout=timeout)
    for _ in range(50):
        if not _group(child.pid):
            break
        time.sleep(0.2)
    assert not _group(child.pid), "processes left running after Ctrl-C"
    out, err = (bytes(streams[name]).decode(errors="replace") for name in ("stdout", "stderr"))
    return subprocess.CompletedProcess(child.args, child.returncode, out, err)


def assert_one_line(done: subprocess.CompletedProcess, text: str) -> None:
    assert done.returncode == EXIT_INTERRUPTED, done.stderr
    assert "Traceback" not in done.stderr and "KeyboardInterrupt" not in done.stderr, done.stderr
    shown = TERMINAL_CODES.sub("", done.stderr)  # a progress bar drawn as into a terminal: its cursor codes aside
    lines = [line for line in shown.splitlines() if line.strip() and "━" not in line]  # and its bars
    assert len(lines) == 1 and text in lines[0], done.stderr


@pytest.mark.slow
def test_ctrl_c_on_run_with_dask_workers_is_one_line_and_exit_130():
    done = interrupt(["run", str(MISSION), "--workers", "2"], processes=3)
    assert_one_line(done, "error: interrupted")


@pytest.mark.slow
def test_ctrl_c_on_compare_with_dask_workers_keeps_the_units_and_says_so(tmp_path):
    args = ["compare", str(MISSION), "--solvers", "lm", "--points", "20000", "--repeats", "16", "--workers", "2",
            "-o", str(tmp_path)]  # fmt: skip  (enough work that the Ctrl-C lands while units run: lm is fast)
    done = interrupt(args, processes=3, settle=0.5, ready="units done")
    assert_one_line(done, "interrupted: ")
    assert "run the same command again to resume" in done.stderr


@pytest.mark.slow
def test_ctrl_c_on_train_is_one_line_and_exit_130(tmp_path):
    done = interrupt(["train", "bp", str(MISSION), "--cache-dir", str(tmp_path), "--force"], ready="bp", settle=0.5)
    assert_one_line(done, "error: interrupted")


class _DroppedWith:
    """An object whose finaliser raises: Python swallows the exception and reports it as unraisable."""

    def __init__(self, error: BaseException) -> None:
        self.error = error

    def __del__(self) -> None:
        raise self.error


def test_an_interrupt_python_swallows_is_not_reported_but_other_swallowed_errors_are(monkeypatch, capsys):
    """Ctrl-C that lands in a garbage-collector callback or a finaliser (a Dask client's, say) must not print
    "Exception ignored … Traceback"; main() still ends the command as interrupted."""
    import gc

    from pdmission import cli
    from pdmission.cli import _quiet_after_interrupt
    from pdmission.errors import Interrupted

    monkeypatch.setattr(sys, "unraisablehook", _quiet_after_interrupt)
    monkeypatch.setattr(cli, "_INTERRUPTED", [])  # not interrupted yet
    _DroppedWith(Interrupted())
    gc.collect()
    assert capsys.readouterr().err == ""
    _DroppedWith(ValueError("a real fault"))
    gc.collect()
    assert "ValueError: a real fault" in capsys.readouterr().err
    cli._INTERRUPTED.append(True)  # interrupted: shutting down
    _DroppedWith(AssertionError("a callback the interrupt cut short"))
    gc.collect()
    assert capsys.readouterr().err == ""


def test_a_ctrl_c_inside_a_garbage_collector_callback_is_asked_for_again_not_raised_there(monkeypatch):
    """There Python would swallow the exception (and the command would run on): the handler leaves it to a
    second signal a moment later, which lands in ordinary code and ends the command."""
    import gc

    from pdmission import cli
    from pdmission.errors import Interrupted

    seen = {}

    def callback(phase, info):
        seen.setdefault("frame", sys._getframe())

    gc.callbacks.append(callback)
    try:
        gc.collect()
    finally:
        gc.callbacks.remove(callback)
    asked = []

    class Timer:  # records what the handler asks for again instead of starting a thread
        def __init__(self, delay, function, args):
            self.call = (function, args)

        def start(self):
            asked.append(self.call)

    monkeypatch.setattr(cli.threading, "Timer", Timer)
    monkeypatch.setattr(cli.signal, "signal", lambda *args: None)
    monkeypatch.setattr(cli, "_INTERRUPTED", [])
    gc.callbacks.append(callback)
    try:
        cli._interrupt(signal.SIGINT, seen["frame"])  # inside the callback: not raised, asked for again
    finally:
        gc.callbacks.remove(callback)
    assert asked == [(signal.raise_signal, (signal.SIGINT,))]
    with pytest.raises(Interrupted):  # in ordinary code: raised at once
        cli._interrupt(signal.SIGINT, sys._getframe())
