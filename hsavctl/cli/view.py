"""``hsavctl view``: open a run's Rerun recording in the viewer shipped with rerun-sdk 0.41, in a
window or served to a browser.

With ``--web`` the ``rerun`` CLI serves the recording from a gRPC message proxy and the web viewer
(HTML + wasm) over HTTP, both on free ports of 127.0.0.1 chosen for this session. The web viewer
connects to the proxy only when its page is opened with ``?url=rerun+http://HOST:PORT/proxy``
(the bare page shows Rerun's welcome screen), so the address printed carries that query.

``rerun`` runs in its own process group, which is ended as a whole (SIGTERM, then SIGKILL) when
this command ends, whether by Ctrl-C, SIGTERM, SIGHUP or the viewer exiting; on Linux the server
is also told to stop if this process dies without a chance to clean up.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path
from urllib.parse import quote

import typer

from hsavctl.cli.common import fail, handle_errors
from hsavctl.errors import InputError

HOST = "127.0.0.1"
RRD_MAGIC = b"RRF"  # the first bytes of every .rrd file (followed by the encoding version, "2" in 0.41)
READY_TIMEOUT_S = 60.0  # the server loads the whole recording before it listens
STOP_TIMEOUT_S = 5.0  # between SIGTERM and SIGKILL of the server's process group
_ATTEMPTS = 3  # a free port can be taken by another process between choosing and binding it


class Stopped(Exception):
    """This command was asked to stop by a signal; ``code`` is the conventional 128 + signal."""

    def __init__(self, signum: int):
        super().__init__(signal.Signals(signum).name)
        self.code = 128 + signum


def resolve_recording(target: Path) -> Path:
    """The ``.rrd`` file of ``target``: the file itself, or ``recording.rrd`` inside a run folder.

    Raises:
        InputError: when there is no such file, or the file is not a Rerun recording.
    """
    from hsavctl.io.run_folder import RECORDING as RECORDING_NAME  # imported here: `hsavctl --help` stays fast

    if target.is_dir():
        path = target / RECORDING_NAME
        if not path.is_file():
            raise InputError(f"{target} has no {RECORDING_NAME}. Was the run written with "
                             "outputs.recording: false, or did it not finish? Run it again with "
                             "`hsavctl run` to write the recording.")
        target = path
    elif not target.is_file():
        raise InputError(f"{target} does not exist; pass a run folder or a .rrd file.")
    try:
        with target.open("rb") as f:
            head = f.read(len(RRD_MAGIC))
    except OSError as exc:
        raise InputError(f"{target}: cannot be read ({exc.strerror}).") from None
    if head != RRD_MAGIC:
        raise InputError(f"{target} is not a Rerun recording (.rrd); pass a run folder or a .rrd file.")
    return target


def has_display() -> bool:
    """Whether a native window can be opened (on Linux: DISPLAY or WAYLAND_DISPLAY is set)."""
    if not sys.platform.startswith("linux"):
        return True
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def rerun_command() -> list[str]:
    """How to start the ``rerun`` viewer of the installed rerun-sdk: its binary itself where it can
    be found (the ``rerun`` script is a Python wrapper that would sit between us and the server),
    else the ``rerun`` beside this Python, else the one on PATH, else ``python -m rerun_cli``."""
    import importlib.util

    exe = "rerun.exe" if os.name == "nt" else "rerun"
    candidates = [os.environ.get("RERUN_CLI_PATH")]
    spec = importlib.util.find_spec("rerun_cli")
    if spec is not None and spec.origin:
        candidates.append(str(Path(spec.origin).with_name(exe)))
    candidates += [str(Path(sys.executable).with_name(exe)), shutil.which("rerun")]
    for path in candidates:
        if path and os.path.isfile(path) and os.access(path, os.X_OK):
            return [path]
    return [sys.executable, "-m", "rerun_cli"]


def free_port() -> int:
    """A TCP port of HOST that nothing listens on now."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind((HOST, 0))
        return s.getsockname()[1]


def port_is_free(port: int) -> bool:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        try:
            s.bind((HOST, port))
        except OSError:
            return False
        return True


def web_viewer_url(http_port: int, grpc_port: int) -> str:
    """The page that opens the recording: the web viewer told where the message proxy is."""
    proxy = f"rerun+http://{HOST}:{grpc_port}/proxy"
    return f"http://{HOST}:{http_port}/?url={quote(proxy, safe='')}"


def viewer_args(recording: Path, *, web_ports: tuple[int, int] | None = None, port: int | None = None) -> list[str]:
    """The ``rerun`` arguments that show ``recording``: in a window (its server on ``port``), or
    served to a browser (``web_ports`` = (HTTP port, gRPC port)) without opening one."""
    args = [str(recording)]
    if web_ports is not None:
        http_port, grpc_port = web_ports
        args += ["--serve-web", "--bind", HOST, "--web-viewer-port", str(http_port), "--port", str(grpc_port)]
    elif port is not None:
        args += ["--port", str(port)]
    return args


def _listening(port: int) -> bool:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.settimeout(0.5)
        return s.connect_ex((HOST, port)) == 0


def _die_with_parent():
    """Linux: ask the kernel to send the child SIGTERM when this process dies (even by SIGKILL)."""
    if not sys.platform.startswith("linux"):
        return None
    try:
        import ctypes

        prctl = ctypes.CDLL(None, use_errno=True).prctl  # looked up before fork
    except (OSError, AttributeError):
        return None
    parent = os.getpid()

    def preexec() -> None:
        prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG
        if os.getppid() != parent:  # the parent died before the request took effect
            os._exit(1)

    return preexec


def start(cmd: list[str]) -> subprocess.Popen:
    """Start ``cmd`` in a process group of its own; rerun's info-level log is left out unless
    RUST_LOG asks for it (it would print a second, different address)."""
    env = {**os.environ, "RUST_LOG": os.environ.get("RUST_LOG", "warn")}
    return subprocess.Popen(cmd, start_new_session=True, env=env, stdin=subprocess.DEVNULL,
                            preexec_fn=_die_with_parent())


def stop(proc: subprocess.Popen) -> None:
    """End ``proc`` and everything it started: SIGTERM to its group, SIGKILL after STOP_TIMEOUT_S."""
    for sig in (signal.SIGTERM, signal.SIGKILL):
        with contextlib.suppress(ProcessLookupError, PermissionError):
            os.killpg(proc.pid, sig)
        try:
            proc.wait(STOP_TIMEOUT_S)
            break
        except subprocess.TimeoutExpired:
            continue
    with contextlib.suppress(ProcessLookupError, PermissionError):  # a child that outlived the leader
        os.killpg(proc.pid, signal.SIGKILL)


@contextlib.contextmanager
def stop_on_signals():
    """Turn the first SIGTERM, SIGHUP or SIGINT into :class:`Stopped`, so that the ``finally``
    blocks that stop the server run; later ones are ignored so as not to interrupt that clean-up
    (which ends in SIGKILL anyway). The previous handlers are restored afterwards."""
    received: list[int] = []

    def raise_stopped(signum, _frame):
        if not received:
            received.append(signum)
            raise Stopped(signum)

    names = ("SIGTERM", "SIGINT", "SIGHUP")
    previous = {n: signal.signal(getattr(signal, n), raise_stopped) for n in names if hasattr(signal, n)}
    try:
        yield
    finally:
        for n, handler in previous.items():
            signal.signal(getattr(signal, n), handler)


def serve_web(recording: Path, http_port: int | None) -> tuple[subprocess.Popen, str]:
    """Start the server of ``recording`` for the web viewer; return it and the address that opens
    the recording once both its ports listen.

    Raises:
        InputError: when ``http_port`` is taken.
    """
    if http_port is not None and not port_is_free(http_port):
        raise InputError(f"--port {http_port}: {HOST}:{http_port} is in use; choose another port, "
                         "or leave --port out to use a free one.")
    for _ in range(_ATTEMPTS):
        web, grpc = http_port or free_port(), free_port()
        if web == grpc:
            continue
        proc = start(rerun_command() + viewer_args(recording, web_ports=(web, grpc)))
        try:
            deadline = time.monotonic() + READY_TIMEOUT_S
            while proc.poll() is None and time.monotonic() < deadline:
                if _listening(web) and _listening(grpc):
                    return proc, web_viewer_url(web, grpc)
                time.sleep(0.05)
        except BaseException:
            stop(proc)
            raise
        stop(proc)
    fail(f"the Rerun Viewer could not serve {recording} on {HOST} (see its messages above).", 1)
    raise AssertionError("unreachable")


def view(
    target: Path = typer.Argument(..., help="A run folder (its recording.rrd is opened) or a .rrd file."),
    web: bool = typer.Option(False, "--web", help="Serve the web viewer on localhost instead of opening a window; "
                                                  "prints the address that opens the recording."),
    port: int = typer.Option(None, "--port", min=1, max=65535,
                             help="With --web: the web viewer's HTTP port (default: a free port); "
                                  "otherwise the native viewer's server port."),
) -> None:
    """Open a run's Rerun recording in the Rerun Viewer (rerun-sdk 0.41)."""
    with handle_errors():
        from hsavctl.io.recording import RERUN_VERSION  # imported here: it imports numpy

        recording = resolve_recording(target)
        display = has_display()
        if not web and not display:
            fail("the Rerun Viewer needs a display, and neither DISPLAY nor WAYLAND_DISPLAY is set. "
                 "Use `hsavctl view --web` to serve the web viewer on localhost (forward the port over "
                 f"ssh if needed), or copy {recording} to a machine with the Rerun Viewer "
                 f"{RERUN_VERSION} (pip install 'rerun-sdk=={RERUN_VERSION}.*') and run `rerun {recording.name}`.", 1)
        proc = None
        code = 0
        try:
            with stop_on_signals():
                try:
                    if web:
                        proc, url = serve_web(recording, port)
                        typer.echo(f"Serving {recording} to the Rerun web viewer {RERUN_VERSION}; open "
                                   "this address (Ctrl-C to stop):", err=True)
                        typer.echo(url)
                        if display:
                            import webbrowser

                            webbrowser.open(url)
                    else:
                        proc = start(rerun_command() + viewer_args(recording, port=port))
                    code = proc.wait()
                finally:
                    if proc is not None:
                        stop(proc)
        except FileNotFoundError as exc:
            fail(f"could not start the Rerun Viewer ({exc.filename}); install rerun-sdk {RERUN_VERSION} "
                 f"(pip install 'rerun-sdk=={RERUN_VERSION}.*').", 1)
        except Stopped as exc:
            typer.echo(f"stopped ({exc})", err=True)
            raise typer.Exit(exc.code) from None
        if code != 0:
            fail(f"the Rerun Viewer exited with status {code}", 1)


def register(app: typer.Typer) -> None:
    app.command(name="view")(view)
