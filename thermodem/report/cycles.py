"""Temperature paths in the results: per-segment tables and the value after each full cycle.

A path's segment rows (``stage`` = "segment", written by :mod:`thermodem.runner.summary`) are
grouped like every other result (:func:`thermodem.report.rows.group`: a paper row, or
``<card>/<sample without its suffix>``), so the realisations of one sample (other seeds:
``medium1000.a``, ``medium1000.b``, ...) fall into one series per (group, p_T target, path).
Each series holds, per segment, the mean ± sample standard deviation over its realisations of
:data:`SEGMENT_COLUMNS`; the quantity a path is judged by is p [kPa] on a ``fixed_cell``
boundary and the volumetric strain ε_v [-] on ``constant_stress`` (:func:`main_quantity`).
The value *after a full cycle* is that quantity at the end of every segment that returns the
path to T_0 (``cycle_end`` = 1, 2, ...).

:func:`path_series` builds the series (shared with :mod:`thermodem.report.cycles_plot`);
:func:`path_tables` turns them into :class:`~thermodem.report.tables.PlainTable` (one per
series, then one of the after-cycle values across every series); :func:`path_csv` gives the
long-format CSVs (``cycles_segments.csv``, ``cycles_after.csv``). No paper values: the paper ran
no path.
"""

from __future__ import annotations

import csv
import io
from dataclasses import dataclass, field
from typing import Any

from thermodem.report.rows import MISSING, fmt, group, mean_sd, num

# per segment: averaged over the realisations (mean, sd)
SEGMENT_COLUMNS = (
    "p_kPa",
    "dp_kPa",
    "p_eq14_kPa",
    "eps_v",
    "eps_v_similarity",
    "e",
    "Z",
    "Z_mech",
    "new_contacts",
    "lost_contacts",
    "mean_displacement_m",
    "max_displacement_m",
    "steps",
)


def main_quantity(boundary: str | None) -> tuple[str, str]:
    """(column, label) a path is judged by: p on a fixed cell, ε_v under constant stress."""
    if boundary == "constant_stress":
        return "eps_v", "ε_v"
    return "p_kPa", "p [kPa]"


@dataclass
class Segment:
    """One segment of a series: its temperatures and the realisations' mean / sd / count."""

    number: int
    T_start_K: float
    T_end_K: float
    cycle_end: int | None
    mean: dict[str, float | None] = field(default_factory=dict)
    sd: dict[str, float | None] = field(default_factory=dict)
    n: int = 0
    converged: int = 0  # realisations whose segment converged
    contacts_open: int = 0  # realisations whose contacts opened (p = 0)


@dataclass
class Series:
    """One path of one sample group at one p_T target: its segments in order."""

    card: str
    group: str
    p_T_target_kPa: float | None
    path: str
    boundary: str
    application: str
    p_T_kPa: dict[str, float | None]  # mean, sd of the reference p_T over the realisations
    n_particles: list[int]
    segments: list[Segment]

    @property
    def n(self) -> int:
        return max((s.n for s in self.segments), default=0)

    @property
    def title(self) -> str:
        return f"{self.group}, p_T = {fmt(self.p_T_target_kPa, 0)} kPa, path {self.path}"


def path_series(rows: list[dict[str, Any]]) -> list[Series]:
    """Every (card, group, p_T target, path) of the segment rows, realisations combined."""
    buckets: dict[tuple, dict[int, list[dict[str, Any]]]] = {}
    for r in rows:
        if r.get("stage") != "segment" or r.get("segment") is None:
            continue
        key = (str(r.get("card")), group(r), num(r.get("p_T_target_kPa")), str(r.get("path")))
        buckets.setdefault(key, {}).setdefault(int(r["segment"]), []).append(r)
    out = []
    for (card, label, p_T, path), by_seg in buckets.items():
        segments = [_segment(k, by_seg[k]) for k in sorted(by_seg)]
        first = by_seg[min(by_seg)]
        mean, sd = mean_sd([r.get("p_T_kPa") for r in first])
        sizes = sorted({int(r["n_particles"]) for r in first if r.get("n_particles")})
        out.append(
            Series(card, label, p_T, path, str(first[0].get("boundary", "fixed_cell")),
                   str(first[0].get("application", "step")), {"mean": mean, "sd": sd}, sizes,
                   segments)
        )  # fmt: skip
    out.sort(key=lambda s: (s.card, s.path, s.group, s.p_T_target_kPa or 0.0))
    return out


def _segment(k: int, rs: list[dict[str, Any]]) -> Segment:
    r0 = rs[0]
    seg = Segment(k, float(r0["T_start_K"]), float(r0["T_end_K"]), r0.get("cycle_end"), n=len(rs))
    for col in SEGMENT_COLUMNS:
        seg.mean[col], seg.sd[col] = mean_sd([r.get(col) for r in rs])
    seg.converged = sum(1 for r in rs if r.get("converged") is True)
    seg.contacts_open = sum(1 for r in rs if r.get("contacts_open") is True)
    return seg


def after_cycles(s: Series) -> list[Segment]:
    """The segments of ``s`` that end a full cycle (back at T_0), in order."""
    return [g for g in s.segments if g.cycle_end]


def _value(seg: Segment, col: str, digits: int, sci: bool = False) -> str:
    m, sd = seg.mean.get(col), seg.sd.get(col)
    if m is None:
        return MISSING
    text = f"{m:.{digits}e}" if sci else f"{m:.{digits}f}"
    if sd is not None:
        text += f" ± {sd:.{digits}e}" if sci else f" ± {sd:.{digits}f}"
    return text


def _um(seg: Segment, col: str) -> str:
    m = seg.mean.get(col)
    return MISSING if m is None else f"{m * 1e6:.3g}"


def _segment_cells(s: Series, g: Segment) -> tuple[str, ...]:
    col, _ = main_quantity(s.boundary)
    fixed = s.boundary != "constant_stress"
    main = _value(g, col, 3) if fixed else _value(g, col, 3, sci=True)
    ref = _value(g, "p_eq14_kPa", 3) if fixed else _value(g, "eps_v_similarity", 3, sci=True)
    opened = f" (open {g.contacts_open})" if g.contacts_open else ""
    return (
        str(g.number),
        f"{g.T_start_K:+g} → {g.T_end_K:+g}",
        main + opened,
        ref,
        _value(g, "e", 4),
        _value(g, "Z", 3),
        _value(g, "Z_mech", 3),
        fmt(g.mean.get("new_contacts"), 1),
        fmt(g.mean.get("lost_contacts"), 1),
        _um(g, "mean_displacement_m"),
        _um(g, "max_displacement_m"),
        fmt(g.mean.get("steps"), 0),
        f"{g.converged}/{g.n}",
    )


def _segment_heads(boundary: str) -> tuple[str, ...]:
    fixed = boundary != "constant_stress"
    main = "p [kPa]" if fixed else "ε_v"
    ref = "p eq. 14 [kPa]" if fixed else "ε_v similarity"
    return ("segment", "T [K]", main, ref, "e", "Z", "Z_mech", "made", "lost",
            "mean disp. [µm]", "max disp. [µm]", "steps", "converged")  # fmt: skip


SEGMENT_NOTE = (
    "mean ± sd over the realisations (other seeds); T relative to T_0 (the p_T state); made / "
    "lost: contacts against the segment's start (mean); disp.: particle displacement over the "
    "segment; p eq. 14: eq. (14) from the state the segment starts in; ε_v similarity: "
    "(1 + αT)^3 − 1, the exact value of a homogeneous packing scaled by (1 + αT)"
)


def path_tables(rows: list[dict[str, Any]]) -> list[Any]:
    """One PlainTable per path series (every segment), then the after-cycle values of all."""
    from thermodem.report.tables import PlainTable

    series = path_series(rows)
    out = []
    for s in series:
        n = f"N = {', '.join(map(str, s.n_particles))}, {s.n} realisation(s)"
        out.append(
            PlainTable(
                f"{s.title} ({s.boundary}, {s.application}; {n}; p_T measured "
                f"{fmt(s.p_T_kPa['mean'], 3)} kPa)",
                _segment_heads(s.boundary),
                [_segment_cells(s, g) for g in s.segments],
                note=SEGMENT_NOTE,
            )
        )
    if any(after_cycles(s) for s in series):
        out.append(after_cycle_table(series))
    return out


def after_cycle_summary(rows: list[dict[str, Any]]) -> Any:
    """The after-cycle PlainTable of ``rows`` (None when no path has completed a cycle)."""
    series = path_series(rows)
    return after_cycle_table(series) if any(after_cycles(s) for s in series) else None


AFTER_COLUMNS = ("card", "sample", "p_T [kPa]", "path", "boundary", "cycle", "value", "n")


def after_cycle_table(series: list[Series]) -> Any:
    """The quantity of each path (p, or ε_v) after every full cycle, mean ± sd."""
    from thermodem.report.tables import PlainTable

    rows = []
    for s in series:
        col, label = main_quantity(s.boundary)
        sci = s.boundary == "constant_stress"
        for g in after_cycles(s):
            rows.append(
                (s.card, s.group, fmt(s.p_T_target_kPa, 0), s.path, s.boundary,
                 str(g.cycle_end), f"{label} = {_value(g, col, 3, sci=sci)}", str(g.n))
            )  # fmt: skip
    return PlainTable(
        "Temperature paths: the value after each full cycle (back at T_0)",
        AFTER_COLUMNS,
        rows,
        note="p on a fixed cell, ε_v = V/V_T − 1 under constant stress; mean ± sd over the "
        "realisations",
    )


def path_csv(rows: list[dict[str, Any]]) -> dict[str, str]:
    """{file name: text} of the long-format CSVs (empty without segment rows): every segment's
    mean and sd per column, and the after-cycle values."""
    series = path_series(rows)
    if not series:
        return {}
    head = ["card", "group", "p_T_target_kPa", "path", "boundary", "application", "segment"]
    head += ["T_start_K", "T_end_K", "cycle_end", "n", "converged", "contacts_open"]
    seg_buf, after_buf = io.StringIO(), io.StringIO()
    ws, wa = csv.writer(seg_buf, lineterminator="\n"), csv.writer(after_buf, lineterminator="\n")
    ws.writerow(head + [f"{c}{sfx}" for c in SEGMENT_COLUMNS for sfx in ("", "_sd")])
    wa.writerow(["card", "group", "p_T_target_kPa", "path", "boundary", "cycle", "quantity",
                 "mean", "sd", "n"])  # fmt: skip
    for s in series:
        who = [s.card, s.group, _r(s.p_T_target_kPa), s.path, s.boundary]
        for g in s.segments:
            vals = [_r(x) for c in SEGMENT_COLUMNS for x in (g.mean.get(c), g.sd.get(c))]
            ws.writerow([*who, s.application, g.number, _r(g.T_start_K), _r(g.T_end_K),
                         g.cycle_end or "", g.n, g.converged, g.contacts_open, *vals])  # fmt: skip
        col, _ = main_quantity(s.boundary)
        for g in after_cycles(s):
            wa.writerow([*who, g.cycle_end, col, _r(g.mean.get(col)), _r(g.sd.get(col)), g.n])
    return {"cycles_segments.csv": seg_buf.getvalue(), "cycles_after.csv": after_buf.getvalue()}


def _r(x: Any) -> str:
    return "" if x is None else repr(x)
