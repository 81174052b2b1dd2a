"""Which task may run next: the status of every task of a run and the queue of ready ones.

A task is *ready* when its parent is done (or it has none). Ready tasks are handed out
compression first (approach, compress, lattice), then the segments of temperature paths (a
path is a chain: its next segment is the longest wait), then heat, and within a kind in plan
order, the order of ``plan()``; a heap keeps that in O(log n) per task, and a children index makes a finished
task release exactly its own children, so the cost of scheduling one task does not grow with the
size of the run. A failed task takes its descendants with it (``skipped``, each with its reason);
a done task can be *reopened* (its snapshot turned out unreadable) and is then computed again
before the children that need it. :meth:`TaskQueue.leftover` names any task that the run did not
get to, so none is dropped silently.
"""

from __future__ import annotations

import heapq

from thermodem.runner.graph import Task

WAITING, QUEUED, RUNNING, DONE, FAILED, SKIPPED = (
    "waiting",
    "queued",
    "running",
    "done",
    "failed",
    "skipped",
)
_PRIORITY = {"approach": 0, "compress": 1, "lattice": 2, "segment": 2, "heat": 3}


class TaskQueue:
    """The status of each task (``status[key]``) and the heap of ready ones."""

    def __init__(self, tasks: dict[str, Task], order: list[str]) -> None:
        self.tasks = tasks
        self.index = {k: i for i, k in enumerate(order)}
        self.status = dict.fromkeys(order, WAITING)
        self.children: dict[str, list[str]] = {k: [] for k in order}
        for k in order:
            p = tasks[k].parent
            if p is not None:
                self.children[p].append(k)
        self.heap: list[tuple[int, int, str]] = []
        self.reasons: dict[str, str] = {}  # skipped key -> why it did not run

    # ---- status changes
    def mark_done(self, key: str) -> None:
        """``key`` is complete: release its waiting children."""
        self.status[key] = DONE
        for c in self.children[key]:
            self._offer(c)

    def start(self) -> None:
        """Queue every waiting task whose parent is done (after the done ones were marked)."""
        for k in self.index:
            self._offer(k)

    def running(self, key: str) -> None:
        self.status[key] = RUNNING

    def failed(self, key: str) -> list[str]:
        """``key`` failed: it and its not-done descendants are out; returns those skipped."""
        self.status[key] = FAILED
        skipped: list[str] = []
        stack = list(self.children[key])
        while stack:
            k = stack.pop()
            if self.status[k] in (DONE, FAILED, SKIPPED):
                continue
            self.status[k] = SKIPPED
            self.reasons[k] = f"not run: it needs {self.tasks[key].label}, which failed"
            skipped.append(k)
            stack.extend(self.children[k])
        skipped.sort(key=self.index.__getitem__)
        return skipped

    def reopen(self, key: str) -> None:
        """A done task must be computed again (its output is unreadable)."""
        self.status[key] = WAITING
        self._offer(key)

    def requeue(self, key: str) -> None:
        """A task whose input was not available after all waits for its parent again."""
        self.status[key] = WAITING
        self._offer(key)

    def skip(self, key: str, reason: str) -> None:
        self.status[key] = SKIPPED
        self.reasons[key] = reason

    # ---- handing out
    def pop(self) -> str | None:
        """The next ready task (marked running), or None when none is ready now."""
        while self.heap:
            _p, _i, k = heapq.heappop(self.heap)
            if self.status[k] == QUEUED and self._parent_done(k):
                self.status[k] = RUNNING
                return k
            if self.status[k] == QUEUED:
                self.status[k] = WAITING  # its parent was reopened: offered again when done
        return None

    def leftover(self) -> list[str]:
        """Tasks neither done, failed nor skipped (after a run: those it did not get to)."""
        return [k for k, s in self.status.items() if s in (WAITING, QUEUED, RUNNING)]

    def _parent_done(self, key: str) -> bool:
        p = self.tasks[key].parent
        return p is None or self.status[p] == DONE

    def _offer(self, key: str) -> None:
        if self.status[key] == WAITING and self._parent_done(key):
            self.status[key] = QUEUED
            t = self.tasks[key]
            heapq.heappush(self.heap, (_PRIORITY[t.kind], self.index[key], key))
