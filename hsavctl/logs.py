"""hsavctl's events as Python ``logging`` records (docs/api.md, "Logging").

The library logs to loggers under ``hsavctl`` (``hsavctl.run``, ``hsavctl.networks``,
``hsavctl.compile``, ``hsavctl.sweep``, ``hsavctl.tune``) and installs only a ``NullHandler``
(hsavctl/__init__.py): an application chooses what it sees. The CLI configures a handler on
stderr (:func:`configure`: ``-v``, ``-q``, ``--log-level``, ``--log-format text|json``).

A run's facts (:func:`fact`) are records whose message is ``key = value``; each carries ``fact``,
``fact_value`` and, inside a sweep or a tune, ``run_id``. ``run.log`` is those same records,
formatted by :class:`RunLogFormatter` (``<UTC time> <LEVEL> <key> = <value>``) through a
:class:`RunLogHandler` that :func:`collect` attaches for the run; the run folder writes what it
collected. That handler receives every fact whatever the logger's level, so run.log holds every
fact although a quiet application sees none.
"""

from __future__ import annotations

import contextlib
import contextvars
import datetime as _dt
import json
import logging
import math
import sys
from collections.abc import Iterator, Sequence
from typing import Any

ROOT = "hsavctl"
FORMATS = ("text", "json")
LEVELS = ("DEBUG", "INFO", "WARNING", "ERROR", "CRITICAL")

_RUN_ID: contextvars.ContextVar[str | None] = contextvars.ContextVar("hsavctl_run_id", default=None)
_COLLECTORS: contextvars.ContextVar[tuple[RunLogHandler, ...]] = contextvars.ContextVar("hsavctl_run_log",
                                                                                         default=())


def get_logger(name: str = "") -> logging.Logger:
    """The logger ``hsavctl`` or ``hsavctl.<name>``."""
    return logging.getLogger(f"{ROOT}.{name}" if name else ROOT)


def plain(value: Any) -> str:
    """A value as plain text: numbers as Python writes them (``3043.19``, not ``np.float64(...)``)."""
    if isinstance(value, bool) or value is None:
        return str(value).lower() if isinstance(value, bool) else "null"
    if hasattr(value, "item") and not isinstance(value, (str, bytes)):  # numpy scalars
        value = value.item()
    if isinstance(value, float):
        return repr(value) if math.isfinite(value) else ("nan" if math.isnan(value) else
                                                          "inf" if value > 0 else "-inf")
    return str(value)


def run_log_line(when: str, level: str, key: str, value: Any) -> str:
    """One fact of run.log: ``<UTC time> <LEVEL> <key> = <value>``."""
    return f"{when} {level} {key} = {plain(value)}"


def _utc(created: float) -> str:
    return _dt.datetime.fromtimestamp(created, _dt.UTC).isoformat(timespec="milliseconds")


def utc_now() -> str:
    """The current UTC time as ISO 8601 to the millisecond (``2026-01-31T12:00:00.123+00:00``)."""
    return _dt.datetime.now(_dt.UTC).isoformat(timespec="milliseconds")


def fact(logger: logging.Logger, level: int, key: str, value: Any, *, trailer: Sequence[str] = ()) -> None:
    """Log one fact of a run, ``key = value``: to ``logger``'s handlers if its level allows, and to
    every run log being collected (:func:`collect`) in any case. ``trailer``: lines that follow the
    fact in run.log, indented (a traceback)."""
    extra = {"fact": key, "fact_value": value, "trailer": tuple(trailer)}
    run_id = _RUN_ID.get()
    if run_id is not None:
        extra["run_id"] = run_id
    record = logger.makeRecord(logger.name, level, "(hsavctl)", 0, "%s = %s", (key, plain(value)), None,
                               extra=extra)
    for handler in _COLLECTORS.get():
        handler.handle(record)
    if logger.isEnabledFor(level):
        logger.handle(record)


def event(logger: logging.Logger, level: int, msg: str, *args: Any, **fields: Any) -> None:
    """Log an event that is not a run fact (a sweep batch, a retry) with ``fields`` (the JSON format
    writes them) and the run id (``run_id`` among the fields, or the current one) on the record."""
    if not logger.isEnabledFor(level):
        return
    run_id = fields.pop("run_id", None) or _RUN_ID.get()
    extra = {"fields": fields, **({"run_id": run_id} if run_id is not None else {})}
    logger.log(level, msg, *args, extra=extra)


class RunLogFormatter(logging.Formatter):
    """run.log's line: ``<UTC time to the ms> <LEVEL> <key> = <value>``, then the trailer's lines
    indented by four spaces. A record that is not a fact gives ``<logger> = <message>``."""

    def format(self, record: logging.LogRecord) -> str:
        key = getattr(record, "fact", None)  # the attributes fact() puts on its records (extra=)
        value = getattr(record, "fact_value", None) if key is not None else record.getMessage()
        line = run_log_line(_utc(record.created), record.levelname, key if key is not None else record.name, value)
        return "\n".join([line, *(f"    {t}" for t in getattr(record, "trailer", ()))])


class RunLogHandler(logging.Handler):
    """Collects one run's records as run.log lines (:class:`RunLogFormatter`)."""

    def __init__(self) -> None:
        super().__init__(logging.DEBUG)
        self.setFormatter(RunLogFormatter())
        self.lines: list[str] = []

    def emit(self, record: logging.LogRecord) -> None:
        self.lines.extend(self.format(record).split("\n"))


@contextlib.contextmanager
def collect() -> Iterator[RunLogHandler]:
    """Collect the facts logged in this context (this thread or task) into a :class:`RunLogHandler`."""
    handler = RunLogHandler()
    token = _COLLECTORS.set((*_COLLECTORS.get(), handler))
    try:
        yield handler
    finally:
        _COLLECTORS.reset(token)


@contextlib.contextmanager
def run_id(value: str | None) -> Iterator[None]:
    """Put ``run_id`` on every record logged in this context (a sweep's or a tune's run)."""
    token = _RUN_ID.set(value)
    try:
        yield
    finally:
        _RUN_ID.reset(token)


class JsonFormatter(logging.Formatter):
    """One JSON object per record, on one line: time (UTC), level, logger, message, and the
    record's fact, value, run_id and fields when it has them."""

    def format(self, record: logging.LogRecord) -> str:
        out: dict[str, Any] = {"time": _utc(record.created), "level": record.levelname, "logger": record.name,
                               "message": record.getMessage()}
        if (fact := getattr(record, "fact", None)) is not None:
            out["fact"] = fact
            out["value"] = _json_value(getattr(record, "fact_value", None))
        if (run := getattr(record, "run_id", None)) is not None:
            out["run_id"] = run
        for k, v in (getattr(record, "fields", None) or {}).items():
            out[k] = _json_value(v)
        if record.exc_info:
            out["exception"] = self.formatException(record.exc_info)
        return json.dumps(out, allow_nan=False)


def _json_value(value: Any) -> Any:
    if hasattr(value, "item") and not isinstance(value, (str, bytes)):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, (str, int, float, bool)) or value is None:
        return value
    return str(value)


class TextFormatter(logging.Formatter):
    """``<UTC time> <LEVEL> <logger>: <message>`` (and `` [run <id>]`` inside a sweep)."""

    def format(self, record: logging.LogRecord) -> str:
        rid = getattr(record, "run_id", None)
        text = f"{_utc(record.created)} {record.levelname} {record.name}: {record.getMessage()}"
        text += f" [run {rid}]" if rid is not None else ""
        return text + (f"\n{self.formatException(record.exc_info)}" if record.exc_info else "")


_CLI_HANDLER: logging.Handler | None = None
PRINT_COMPILE_NOTICE = True  # hsavctl/compile_notice.py prints its notice on stderr too (configure decides)


def configure(level: str = "WARNING", fmt: str = "text", stream=None) -> logging.Handler:
    """What the CLI does: one handler on the ``hsavctl`` logger, writing to ``stream`` (stderr) at
    ``level`` in ``fmt`` (``text``, or ``json``: one object per line). Replaces the handler an
    earlier call installed; the compile notice is then printed only through it."""
    global _CLI_HANDLER, PRINT_COMPILE_NOTICE
    if level not in LEVELS:
        raise ValueError(f"log level {level!r}: expected one of {', '.join(LEVELS)}")
    if fmt not in FORMATS:
        raise ValueError(f"log format {fmt!r}: expected one of {', '.join(FORMATS)}")
    logger = get_logger()
    if _CLI_HANDLER is not None:
        logger.removeHandler(_CLI_HANDLER)
    handler = logging.StreamHandler(stream if stream is not None else sys.stderr)
    handler.setFormatter(JsonFormatter() if fmt == "json" else TextFormatter())
    logger.addHandler(handler)
    logger.setLevel(level)
    _CLI_HANDLER = handler
    PRINT_COMPILE_NOTICE = fmt == "text" and level == "WARNING"  # else the handler shows it, or -q hides it
    return handler
