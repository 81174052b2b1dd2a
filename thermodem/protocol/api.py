"""The contract between the runner and the protocol stages (implemented in compress.py / heat.py).

Every stage is a pure function of (input state, contact history, card fields) -> StageResult, so the
runner can key it by a hash of exactly those inputs, snapshot its output, and resume from it.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from thermodem.dem.state import ContactHistory, State

Progress = Callable[
    [dict[str, Any]], None
]  # called with e.g. {"stage": "compress 100 kPa", "p_kPa": 87.1, "e": 0.66, "Z": 5.1, "eta_s": 12}


@dataclass
class StageResult:
    state: State
    history: ContactHistory
    observables: dict[
        str, float | int | str
    ]  # p_kPa, e, Z, Z_mech, rattler_fraction, ufr, steps, wall_s, ...
    extra: dict[str, Any] = field(
        default_factory=dict
    )  # e.g. stress tensor, contact table for the snapshot
