"""The contract between the runner and the protocol stages (implemented in compress.py / heat.py).

Every stage is a pure function of (input state, contact history, card fields) -> StageResult, so the
runner can key it by a hash of exactly those inputs, snapshot its output, and resume from it.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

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


@dataclass
class Checkpoint:
    """Where a long stage saves itself, and how often (wall seconds): an interrupted stage
    resumes from its last save bit for bit. One ``.npz`` written atomically (`_atomic`), tagged with the task key and the code version; a file with other tags is
    ignored."""

    path: Path
    tag: str
    interval_s: float = 60.0

    def load(self) -> dict[str, np.ndarray] | None:
        if not self.path.exists():
            return None
        try:
            with np.load(self.path) as z:
                data = {k: z[k] for k in z.files}
        except (OSError, ValueError, EOFError):
            return None  # a torn or foreign file: start the stage afresh
        return data if str(data.get("tag", "")) == self.tag else None

    def save(self, arrays: dict[str, np.ndarray]) -> None:
        from thermodem._atomic import atomic_write

        def write(tmp: str) -> None:
            with open(tmp, "wb") as fh:
                np.savez(fh, tag=np.array(self.tag), **arrays)

        self.path.parent.mkdir(parents=True, exist_ok=True)
        atomic_write(self.path, write)

    def clear(self) -> None:
        """Remove the checkpoint and any temporary file a killed save left beside it."""
        self.path.unlink(missing_ok=True)
        for tmp in self.path.parent.glob(f".{self.path.name}.*.tmp"):
            tmp.unlink(missing_ok=True)
