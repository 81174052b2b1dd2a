"""The contract between the runner and the protocol stages (compress.py, heat.py, path.py).

Every stage is a pure function of (input state, contact history, card fields) -> StageResult, so the
runner can key it by a hash of exactly those inputs, snapshot its output, and resume from it.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np

from thermodem.dem.state import ContactHistory, State

if TYPE_CHECKING:
    from thermodem.dem.engine import Engine

Progress = Callable[
    [dict[str, Any]], None
]  # called with e.g. {"stage": "compress 100 kPa", "p_kPa": 87.1, "e": 0.66, "Z": 5.1, "eta_s": 12}


class Drive(Protocol):
    """Something that drives a stage's time steps while it lasts (a temperature ramp,
    protocol.path.Ramp): ``advance(eng, n)`` takes the n steps of one check interval in place of
    ``eng.run(n)``; ``done(eng)`` says whether the driving is over (a stage cannot end before)."""

    def advance(self, eng: Engine, n: int) -> bool: ...

    def done(self, eng: Engine) -> bool: ...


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
    resumes from its last save bit for bit. One ``.npz`` written atomically (`_atomic`), tagged
    with the task key and the code version (a file with other tags is ignored) and carrying the
    sha256 of its arrays: a file that does not read back whole (torn, truncated, altered) is
    removed by :meth:`load`, which says why in ``problem``, and the stage starts afresh."""

    path: Path
    tag: str
    interval_s: float = 60.0
    problem: str | None = field(default=None, compare=False)

    def load(self) -> dict[str, np.ndarray] | None:
        self.problem = None
        if not self.path.exists():
            return None
        try:
            with np.load(self.path) as z:
                data = {k: z[k] for k in z.files}
        except Exception as exc:  # noqa: BLE001 - zip, zlib, OS errors: any unreadable file
            self._discard(f"unreadable ({type(exc).__name__}: {exc})")
            return None
        checksum = data.pop("checksum", None)
        if checksum is None or str(checksum) != _digest(data):
            self._discard("its checksum does not match its contents")
            return None
        return data if str(data.get("tag", "")) == self.tag else None

    def _discard(self, why: str) -> None:
        self.problem = f"checkpoint {self.path} is corrupt ({why}): discarded, the stage restarts"
        self.path.unlink(missing_ok=True)

    def save(self, arrays: dict[str, np.ndarray]) -> None:
        from thermodem._atomic import atomic_write

        data = {"tag": np.array(self.tag), **{k: np.asarray(v) for k, v in arrays.items()}}
        checksum = np.array(_digest(data))

        def write(tmp: str) -> None:
            with open(tmp, "wb") as fh:
                np.savez(fh, checksum=checksum, **data)

        self.path.parent.mkdir(parents=True, exist_ok=True)
        atomic_write(self.path, write)

    def clear(self) -> None:
        """Remove the checkpoint and any temporary file a killed save left beside it."""
        self.path.unlink(missing_ok=True)
        for tmp in self.path.parent.glob(f".{self.path.name}.*.tmp"):
            tmp.unlink(missing_ok=True)


def _digest(arrays: dict[str, np.ndarray]) -> str:
    """sha256 over the arrays' names, dtypes, shapes and bytes (in name order)."""
    import hashlib

    h = hashlib.sha256()
    for name in sorted(arrays):
        a = np.ascontiguousarray(arrays[name])
        h.update(f"{name}|{a.dtype.str}|{a.shape}|".encode())
        h.update(a.tobytes())
    return h.hexdigest()
