"""What a terminal shows: the run's live view, its summary, and the paper tables as rich tables.

:class:`RunDisplay` follows a run's events (a line per running task, refreshed, with task k of N
and the time left; a line per finished one; without a terminal, heartbeat lines at a steady
interval, :func:`heartbeat_interval`); :func:`run_summary` is the card's results printed after
a run, with the paper's values beside them only where the card runs the paper's experiment
(:mod:`thermodem.report.match`; otherwise no paper column and one line saying why);
:func:`rich_tables` renders the :class:`~thermodem.report.tables.PaperTable` list and every other
result for ``thermodem table``. rich is imported inside the functions, so importing the package
stays light.
"""

from __future__ import annotations

import os
import threading
from collections.abc import Mapping
from typing import Any, Self

from thermodem.report.match import (
    LATTICE_ROWS,
    RANDOM_ROWS,
    annotate,
    paper_value,
    why_not_paper,
)
from thermodem.report.progress import KERNEL_TEXT, METHOD, RunProgress, duration
from thermodem.report.rows import fmt
from thermodem.report.tables import SIGN, PaperTable, dT_label, other_results


def rich_tables(tables: list[PaperTable], rows: list[dict[str, Any]] | None = None) -> Any:
    """The paper tables (ours | paper), then every result of ``rows`` without a paper cell
    (`thermodem.report.tables.other_results`) and the line saying which samples named after a
    paper row were not compared, and why."""
    from rich.console import Group
    from rich.table import Table
    from rich.text import Text

    parts: list[Any] = []
    for t in tables:
        rt = Table(title=Text(t.title), title_justify="left")
        for c in t.label_columns:
            rt.add_column(Text(c))
        for p in t.p_T:
            rt.add_column(Text(f"p_T {p} kPa\nours | paper"), justify="right")
        for labels, cells in t.rows:
            rt.add_row(*labels, *(Text(c.text()) for c in cells))
        parts.append(rt)
        if t.n_missing:
            parts.append(Text(f"  {t.n_missing} of {t.n_cells} cells not computed yet (—)"))
    for t in other_results(rows or []):
        rt = Table(title=Text(t.title), title_justify="left")
        for c in t.columns:
            rt.add_column(Text(c), justify="left" if c in ("card", "sample", "mode") else "right")
        for row in t.rows:
            rt.add_row(*(Text(c) for c in row))
        parts.append(rt)
        if t.note:
            parts.append(Text(f"  {t.note}"))
    why = why_not_paper(rows or [])
    if why:
        parts.append(Text(why))
    return Group(*parts)


HEARTBEAT_ENV = "THERMODEM_HEARTBEAT_S"
HEARTBEAT_S = 10.0  # default interval of the heartbeat lines without a terminal [s]


def heartbeat_interval(seconds: float | None = None) -> float:
    """The heartbeat interval [s]: ``seconds`` if given, else $THERMODEM_HEARTBEAT_S, else 10;
    0 (or less) turns it off. A value that is not a number is an error naming the variable."""
    if seconds is not None:
        return max(0.0, float(seconds))
    text = os.environ.get(HEARTBEAT_ENV, "").strip()
    if not text:
        return HEARTBEAT_S
    try:
        return max(0.0, float(text))
    except ValueError:
        raise ValueError(f"{HEARTBEAT_ENV}={text!r} is not a number of seconds") from None


class RunDisplay:
    """A run's live view, from its events (facts: :class:`~thermodem.report.progress.RunProgress`).

    On a terminal: one refreshed line per running task (task k of N, stage, p, target, e, Z,
    steps, time, stage left; or that its worker is compiling / loading the Numba kernels) above
    the counts, elapsed time and run left. Without one (a log): a line when the run starts, one
    per finished task, and every ``heartbeat_s`` (:func:`heartbeat_interval`) the same facts as
    plain ``progress`` lines, from a background thread."""

    def __init__(self, console: Any, heartbeat_s: float | None = None) -> None:
        self.console = console
        self.progress = RunProgress()
        self.heartbeat_s = heartbeat_interval(heartbeat_s)
        self.live = None
        self._lock = threading.RLock()
        self._stop = threading.Event()
        self._beat: threading.Thread | None = None

    def __enter__(self) -> Self:
        if self.console.is_terminal:
            from rich.live import Live

            self.live = Live(
                self._render(),
                console=self.console,
                refresh_per_second=4,
                transient=True,
                get_renderable=self._render,
            )
            self.live.__enter__()
        elif self.heartbeat_s > 0:
            self._beat = threading.Thread(target=self._heartbeat, name="thermodem-heartbeat")
            self._beat.daemon = True
            self._beat.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._stop.set()
        if self._beat is not None:
            self._beat.join()
            self._beat = None
        if self.live is not None:
            self.live.__exit__(*exc)
            self.live = None

    def _heartbeat(self) -> None:
        while not self._stop.wait(self.heartbeat_s):
            with self._lock:
                pr = self.progress
                if pr.planned and pr.n_computed + len(pr.failed) < pr.n_to_run:
                    for line in pr.heartbeat():
                        self._print(line)

    def _print(self, text: str) -> None:
        self.console.print(text, markup=False, highlight=False, soft_wrap=True)

    def _render(self) -> Any:
        from rich.console import Group
        from rich.table import Table
        from rich.text import Text

        with self._lock:
            pr = self.progress
            t = Table(box=None, pad_edge=False, show_edge=False)
            for c in ("task", "running stage", "p [kPa]", "target [kPa]", "e", "Z", "steps",
                      "time", "stage left"):  # fmt: skip
                t.add_column(Text(c), justify="left" if c == "running stage" else "right")
            now = pr.clock()
            for key, run in sorted(pr.running.items(), key=lambda kv: kv[1].ordinal):
                p = run.progress
                label = run.task.label if run.task is not None else key
                if run.kernels is not None:
                    label += f"\n  {KERNEL_TEXT.get(run.kernels, run.kernels)}"
                t.add_row(
                    f"{run.ordinal}/{pr.n_to_run}", Text(label), fmt(p.get("p_kPa"), 3),
                    fmt(p.get("target_kPa"), 3), fmt(p.get("e"), 4), fmt(p.get("Z"), 3),
                    str(p.get("steps", "")), duration(now - run.t0), pr.stage_left_text(key),
                )  # fmt: skip
            return Group(t, Text(pr.summary_line()), Text(f"({METHOD})", style="dim"))

    def event(self, kind: str, info: dict[str, Any]) -> None:
        with self._lock:
            self._event(kind, info)
        if self.live is not None:
            self.live.refresh()

    def _event(self, kind: str, info: dict[str, Any]) -> None:
        pr = self.progress
        run = pr.running.get(info.get("key", ""))
        pr.event(kind, info)
        if kind == "plan" and self.live is None:
            every = f"; a progress line every {self.heartbeat_s:g} s" if (
                self.heartbeat_s > 0 and pr.n_to_run) else ""  # fmt: skip
            self._print(
                f"run: {pr.n_to_run} task(s) to compute, {pr.n_before} already done, "
                f"{pr.capacity} at a time{every}"
            )
        elif kind == "done":
            o = info.get("observables", {})
            extra = f"  dp {fmt(o.get('dp_kPa'), 4)} kPa" if "dp_kPa" in o else ""
            which = f"task {run.ordinal} of {pr.n_to_run}: " if run is not None else ""
            self._print(
                f"done  {which}{info['label']}: p {fmt(o.get('p_kPa'), 4)} kPa{extra}  "
                f"e {fmt(o.get('e'), 4)}  Z {fmt(o.get('Z'), 3)}  "
                f"{o.get('steps', 0)} steps  {info.get('wall_s', 0.0):.1f} s"
            )
        elif kind == "failed":
            self._print(f"FAILED {info['label']}: {info.get('error')}")


def _card_mapping(card: Any) -> Mapping[str, Any] | None:
    if hasattr(card, "model_dump"):
        return card.model_dump(mode="json")
    return card if isinstance(card, Mapping) else None


def run_summary(card: Any, rows: list[dict[str, Any]]) -> Any:
    """The card's results after a run: the compressed states and every heating or cooling case
    with the DEM value and eq. (14) from the measured state; beside them the paper's values
    (Tables 3-6) where the card runs the paper's experiment, otherwise no paper column and one
    line saying why. ``card``: the `thermodem.card.ExperimentCard` (or its mapping)."""
    from rich.console import Group
    from rich.text import Text

    mapping = _card_mapping(card)
    name = mapping.get("name", "") if mapping else str(card)
    rows = annotate([dict(r) for r in rows], mapping)
    with_paper = any(r.get("paper_row") for r in rows)
    parts = [_states_table(name, rows, with_paper), _heats_table(name, rows, with_paper)]
    from thermodem.report.sizes import poly_table  # size distributions (issue 24)

    poly = poly_table(mapping, rows)
    if poly is not None:
        parts.append(poly)
    why = why_not_paper(rows)
    if why:
        parts.append(Text(why))
    return Group(*parts)


def _states_table(card_name: str, rows: list[dict[str, Any]], with_paper: bool) -> Any:
    from rich.table import Table
    from rich.text import Text

    beside = " (ours | paper, Table 4)" if with_paper else ""
    a = Table(title=Text(f"{card_name}: compressed samples{beside}"), title_justify="left")
    for c in ("sample", "p_T target [kPa]", "p_T [kPa]", "e_T", "Z_T", "Z_mech", "steps"):
        a.add_column(Text(c), justify="left" if c == "sample" else "right")
    for r in rows:
        if r.get("stage") not in ("compress", "lattice"):
            continue
        pk = r.get("paper_row")
        ref = (
            paper_value("table4_random_state", pk, r.get("p_T_target_kPa"), None)
            if pk in RANDOM_ROWS
            else None
        )
        e, Z = fmt(r.get("e"), 4), fmt(r.get("Z"), 3)
        if with_paper:
            e = f"{e} | {fmt(ref.get('e_T') if ref else None, 4)}"
            Z = f"{Z} | {fmt(ref.get('Z_T') if ref else None, 3)}"
        a.add_row(
            Text(r["sample"]),
            fmt(r.get("p_T_target_kPa"), 0),
            fmt(r.get("p_kPa"), 3),
            Text(e),
            Text(Z),
            fmt(r.get("Z_mech"), 3),
            str(r.get("steps", "")),
        )
    return a


def _heats_table(card_name: str, rows: list[dict[str, Any]], with_paper: bool) -> Any:
    from rich.table import Table
    from rich.text import Text

    beside = "; paper: Table 3 (p), Tables 5/6 (diff)" if with_paper else ""
    b = Table(
        title=Text(
            f"{card_name}: heating and cooling. p eq14: eq. (14) from the measured p_T, e_T, "
            f"Z_T; diff = (Δp_eq14 − Δp_DEM)/Δp_DEM, {SIGN}{beside}"
        ),
        title_justify="left",
    )
    paper_cols = ("p paper", "diff paper") if with_paper else ()
    for c in ("sample", "p_T [kPa]", "ΔT [K]", "mode", "p DEM", "p eq14", *paper_cols[:1]):
        b.add_column(Text(c), justify="left" if c in ("sample", "mode") else "right")
    for c in ("Δp DEM", "diff", *paper_cols[1:]):
        b.add_column(Text(c), justify="right")
    for r in rows:
        if r.get("stage") != "heat":
            continue
        pk, mode = r.get("paper_row"), r.get("mode")
        p_T, dT = r.get("p_T_target_kPa"), r.get("dT_K")
        ours_p = (fmt(r.get("p_kPa"), 3), fmt(r.get("p_analytical_kPa"), 3))
        ours_d = (fmt(r.get("dp_kPa"), 4), fmt(r.get("difference_percent"), 2, "%"))
        paper_p: tuple[str, ...] = ()
        paper_d: tuple[str, ...] = ()
        if with_paper:
            lattice = pk in LATTICE_ROWS and mode == "fix"
            table = f"table{5 if mode == 'fix' else 6}_{mode}_difference_percent"
            p = paper_value("table3_dem_p_kPa", pk, p_T, dT) if lattice else None
            d = paper_value(table, pk, p_T, dT) if pk in RANDOM_ROWS else None
            paper_p, paper_d = (fmt(p, 1),), (fmt(d, 1, "%"),)
        b.add_row(
            Text(r["sample"]),
            fmt(r.get("p_T_kPa"), 3),
            Text(dT_label(dT)),
            Text(str(mode)),
            *ours_p,
            *paper_p,
            *ours_d,
            *paper_d,
        )
    b.caption = Text("stresses in kPa")
    return b
