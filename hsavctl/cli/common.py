"""Shared CLI plumbing: turn domain errors into one message on stderr and an exit code."""

from __future__ import annotations

import contextlib
import os
import signal
import threading

import typer

from hsavctl.errors import HsavError


class Terminated(BaseException):
    """SIGTERM, raised in the main thread like Ctrl-C's KeyboardInterrupt (exit code 143)."""


def _on_sigterm(signum, frame) -> None:
    raise Terminated()


def fail(message: str, code: int) -> None:
    """Print ``error: <line>`` for each line of ``message`` on stderr and exit with ``code``."""
    typer.echo("\n".join(f"error: {line}" for line in (message.splitlines() or [""])), err=True)
    raise typer.Exit(code)


def _quiet_stdout() -> None:
    """Point stdout at /dev/null, so that the interpreter's last flush into the closed pipe does
    not print a second error on its way out."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, 1)
        os.close(devnull)
    except OSError:
        pass


@contextlib.contextmanager
def handle_errors():
    """Map HsavError to its exit code with its message, never a traceback. SIGINT exits 130 and
    SIGTERM 143, after the work under way has stopped and removed what it had half written."""
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGTERM, _on_sigterm)
    try:
        yield
    except HsavError as exc:
        fail(str(exc), exc.exit_code)
    except BrokenPipeError:  # the reader left (`hsavctl ... | head`): stop quietly, as a Unix tool does
        _quiet_stdout()
        raise typer.Exit(128 + signal.SIGPIPE) from None
    except OSError as exc:  # the environment (a full disk, a read-only folder): exit 2, never a traceback
        where = f"{exc.filename}: " if exc.filename else ""
        fail(f"{where}{exc.strerror or exc}", 2)
    except KeyboardInterrupt:
        typer.echo("interrupted", err=True)
        raise typer.Exit(130) from None
    except Terminated:
        typer.echo("terminated", err=True)
        raise typer.Exit(143) from None
