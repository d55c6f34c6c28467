"""A Ctrl-C that lands as a command ends, or inside the code that tells how it ended, still ends it with exit 130
and the one 'interrupted' line (and a signal asked for again never keeps a finished command waiting)."""

from __future__ import annotations

import signal
import sys

import pytest
import typer

from pdmission import cli
from pdmission.errors import EXIT_BAD_INPUT, EXIT_INTERRUPTED


@pytest.fixture
def fresh(monkeypatch):
    """main() as a fresh process runs it: not interrupted yet, SIGINT restored afterwards."""
    monkeypatch.setattr(cli, "_INTERRUPTED", [], raising=False)
    previous = signal.getsignal(signal.SIGINT)
    yield
    signal.signal(signal.SIGINT, previous)


def _main(monkeypatch, *argv: str) -> int:
    monkeypatch.setattr(sys, "argv", ["pdmission", *argv])
    with pytest.raises(SystemExit) as ended:
        cli.main()
    return ended.value.code


def _ctrl_c_when_told(monkeypatch, text: str) -> None:
    """Ctrl-C arrives while the line holding ``text`` is being told."""
    real = typer.echo

    def echo(message=None, *args, **kwargs):
        if message is not None and text in str(message) and not cli._INTERRUPTED:
            signal.raise_signal(signal.SIGINT)
        return real(message, *args, **kwargs)

    monkeypatch.setattr(cli.typer, "echo", echo)


def test_a_ctrl_c_while_a_usage_error_is_told_is_exit_130_with_the_line(fresh, monkeypatch, capsys):
    _ctrl_c_when_told(monkeypatch, "such option")
    assert _main(monkeypatch, "validate", "--no-such-option") == EXIT_INTERRUPTED
    assert capsys.readouterr().err.splitlines()[-1] == "error: interrupted"


def test_a_ctrl_c_as_the_last_output_is_written_is_exit_130_with_the_line(fresh, monkeypatch, capsys):
    _ctrl_c_when_told(monkeypatch, '"title": "Mission"')
    assert _main(monkeypatch, "schema") == EXIT_INTERRUPTED
    assert capsys.readouterr().err.splitlines() == ["error: interrupted"]


def test_no_ctrl_c_is_no_interrupted_line(fresh, monkeypatch, capsys):
    assert _main(monkeypatch, "validate", "--no-such-option") == EXIT_BAD_INPUT
    assert "interrupted" not in capsys.readouterr().err


def test_a_signal_asked_for_again_does_not_keep_the_process_alive(monkeypatch):
    import gc

    started = []

    class Timer:
        def __init__(self, delay, function, args):
            self.daemon = False

        def start(self):
            started.append(self.daemon)

    def callback(phase, info):
        cli._interrupt(signal.SIGINT, sys._getframe())

    monkeypatch.setattr(cli.threading, "Timer", Timer)
    monkeypatch.setattr(cli, "_INTERRUPTED", [], raising=False)
    gc.callbacks.append(callback)
    try:
        gc.collect()
    finally:
        gc.callbacks.remove(callback)
    assert started and all(started)  # daemon threads: a command that has ended exits without waiting for them


def test_a_worker_that_outlives_its_clusters_shutdown_is_ended(monkeypatch):
    """Closing a local cluster after Ctrl-C ends every worker process it had, even one its shutdown left running
    (one that ignores SIGTERM gets SIGKILL), so that none is alive when the command exits."""
    import subprocess

    from pdmission.studies import executor

    code = "import signal, time; signal.signal(signal.SIGTERM, signal.SIG_IGN); print(1, flush=True); time.sleep(60)"
    stubborn = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE)
    stubborn.stdout.readline()  # its SIGTERM handler is set

    class Failing:
        def close(self):
            raise RuntimeError("the scheduler is gone")

    dask = executor.DaskExecutor.__new__(executor.DaskExecutor)
    dask._cluster, dask.client = None, Failing()
    monkeypatch.setattr(dask, "_worker_pids", lambda: [stubborn.pid])
    monkeypatch.setattr(executor, "END_WAIT_S", 0.3)
    dask._close_quietly()
    assert stubborn.wait(timeout=5) == -signal.SIGKILL
