"""The base of every scenario model: frozen, unknown keys forbidden, no NaN or inf."""

from __future__ import annotations

import itertools

from pydantic import BaseModel, ConfigDict


class Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False,
                              validate_default=True)


def _ascending(events: list, what: str) -> list:
    times = [e.time_s for e in events]
    if any(b < a for a, b in itertools.pairwise(times)):
        raise ValueError(f"{what} events must be in ascending time_s order, got {times}")
    return events
