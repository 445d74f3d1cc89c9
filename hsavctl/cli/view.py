"""``hsavctl view``: open a run's Rerun recording in the viewer shipped with rerun-sdk."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import typer

from hsavctl.cli.common import fail, handle_errors
from hsavctl.errors import InputError

RECORDING_NAME = "recording.rrd"
RERUN_VERSION = "0.41"  # the rerun-sdk / viewer version that writes and reads our recordings
DEFAULT_WEB_PORT = 9090


def resolve_recording(target: Path) -> Path:
    """The ``.rrd`` file of ``target``: the file itself, or ``recording.rrd`` inside a run folder.

    Raises:
        InputError: when there is no such file.
    """
    if target.is_dir():
        path = target / RECORDING_NAME
        if not path.is_file():
            raise InputError(f"{target} has no {RECORDING_NAME}. Was the run written with "
                             "outputs.recording: false, or did it not finish? Run it again with "
                             "`hsavctl run` to write the recording.")
        return path
    if not target.is_file():
        raise InputError(f"{target} does not exist; pass a run folder or a .rrd file.")
    return target


def has_display() -> bool:
    """Whether a native window can be opened (on Linux: DISPLAY or WAYLAND_DISPLAY is set)."""
    if not sys.platform.startswith("linux"):
        return True
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def rerun_command() -> list[str]:
    """How to start the ``rerun`` CLI of the installed rerun-sdk (prefer the one beside this Python)."""
    beside = Path(sys.executable).with_name("rerun.exe" if os.name == "nt" else "rerun")
    if beside.is_file() and os.access(beside, os.X_OK):
        return [str(beside)]
    found = shutil.which("rerun")
    if found:
        return [found]
    return [sys.executable, "-m", "rerun"]


def viewer_args(recording: Path, *, web: bool, port: int | None, display: bool) -> list[str]:
    """The ``rerun`` arguments that show ``recording``: natively, or served to a browser."""
    args = [str(recording)]
    if web:
        # --web-viewer also opens a browser; without a display only serve it (--serve-web).
        args += ["--web-viewer" if display else "--serve-web", "--bind", "127.0.0.1",
                 "--web-viewer-port", str(port if port is not None else DEFAULT_WEB_PORT)]
    elif port is not None:
        args += ["--port", str(port)]
    return args


def view(
    target: Path = typer.Argument(..., help="A run folder (its recording.rrd is opened) or a .rrd file."),
    web: bool = typer.Option(False, "--web", help="Serve the web viewer on localhost instead of opening a window."),
    port: int = typer.Option(None, "--port", min=1, max=65535,
                             help=f"With --web: the web viewer's HTTP port (default {DEFAULT_WEB_PORT}); "
                                  "otherwise the native viewer's server port."),
) -> None:
    """Open a run's Rerun recording in the Rerun Viewer (rerun-sdk 0.41)."""
    with handle_errors():
        recording = resolve_recording(target)
        display = has_display()
        if not web and not display:
            fail("the Rerun Viewer needs a display, and neither DISPLAY nor WAYLAND_DISPLAY is set. "
                 "Use `hsavctl view --web` to serve the web viewer on localhost (forward the port over "
                 f"ssh if needed), or copy {recording} to a machine with the Rerun Viewer "
                 f"{RERUN_VERSION} (pip install 'rerun-sdk=={RERUN_VERSION}.*') and run `rerun {recording.name}`.", 1)
        cmd = rerun_command() + viewer_args(recording, web=web, port=port, display=display)
        if web:
            http_port = port if port is not None else DEFAULT_WEB_PORT
            typer.echo(f"Serving {recording} at http://127.0.0.1:{http_port} (Ctrl-C to stop)", err=True)
        try:
            code = subprocess.call(cmd)
        except FileNotFoundError:
            fail(f"could not start the Rerun Viewer ({cmd[0]}); install rerun-sdk {RERUN_VERSION} "
                 f"(pip install 'rerun-sdk=={RERUN_VERSION}.*').", 1)
        if code != 0:
            fail(f"the Rerun Viewer exited with status {code}", 1)


def register(app: typer.Typer) -> None:
    app.command(name="view")(view)
