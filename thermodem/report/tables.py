"""The paper's Tables 2-6 from results rows, ours beside the paper's, and their files.

:func:`build_tables` fills one :class:`PaperTable` per paper table; every :class:`Cell` reads
"ours | paper" (ours the mean ± sd where a cell has several realisations; "—" without results).
The analytical value beside a DEM value is eq. (14) evaluated from the sample's own measured p_T,
e_T and Z_T; a difference is (dp_analytical - dp_DEM) / dp_DEM in percent with
dp_DEM = p_{T+dT} - p_T measured (Tables 5 and 6); positive means eq. (14) predicts a larger
|dp| than DEM, in heating and cooling alike (:data:`SIGN`). Only results of the paper's experiment
fill a paper cell (:mod:`thermodem.report.match`); every other result is listed row by row by
:func:`other_results` (cooling marked as such), with one line saying why samples named after a
paper row were not compared, and temperature paths get their own section
(:mod:`thermodem.report.cycles`). :func:`write_tables` writes ``tables.md`` and one long-format
CSV per paper table (and the paths' ``cycles_segments.csv`` / ``cycles_after.csv``).
"""

from __future__ import annotations

import csv
import io
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from thermodem import theory
from thermodem._atomic import atomic_write_bytes
from thermodem.report.cycles import path_csv, path_tables
from thermodem.report.match import (
    LATTICE_ROWS,
    MODES,
    PAPER_DT,
    PAPER_P_T,
    RANDOM_ROWS,
    glass_M_alpha,
    in_paper_cell,
    paper_value,
    why_not_paper,
)
from thermodem.report.rows import fmt, index, num

DIFFERENCE = (
    "difference = (Δp_analytical − Δp_DEM) / Δp_DEM, Δp_DEM = p_{T+ΔT} − p_T measured; eq. (14) "
    "from the sample's measured p_T, e_T, Z_T"
)
SIGN = (
    "positive = eq. (14) predicts a larger |Δp| than DEM, in heating (Δp > 0) and cooling "
    "(Δp < 0) alike; below −100 %: opposite signs"
)


@dataclass
class Cell:
    ours: float | None  # the mean over n realisations
    paper: float | None
    digits: int = 1
    paper_digits: int = 1
    suffix: str = ""
    source: str = ""
    sd: float | None = None  # standard deviation over the realisations (n > 1)
    n: int = 1

    @property
    def missing(self) -> bool:
        return self.ours is None

    def text(self, sep: str = " | ") -> str:
        ours = fmt(self.ours, self.digits, self.suffix)
        if self.sd is not None and self.ours is not None:
            ours = f"{fmt(self.ours, self.digits)} ± {fmt(self.sd, self.digits, self.suffix)}"
        return f"{ours}{sep}{fmt(self.paper, self.paper_digits, self.suffix)}"


def _cell(r: dict[str, Any] | None, col: str, paper: Any, **style: Any) -> Cell:
    """The cell of summary row ``r`` (an `index` row: a mean if n > 1) for column ``col``."""
    if r is None:
        return Cell(None, paper, **style)
    return Cell(
        num(r.get(col)), paper, source=r.get("source", ""), sd=num(r.get(f"{col}_sd")),
        n=int(r.get("n", 1)), **style,
    )  # fmt: skip


@dataclass
class PaperTable:
    name: str  # table2 ... table6
    title: str
    label_columns: list[str]
    p_T: tuple[int, ...] = PAPER_P_T
    rows: list[tuple[tuple[str, ...], list[Cell]]] = field(default_factory=list)
    note: str = ""

    @property
    def n_missing(self) -> int:
        return sum(c.missing for _, cells in self.rows for c in cells)

    @property
    def n_cells(self) -> int:
        return sum(len(cells) for _, cells in self.rows)


def build_tables(rows: list[dict[str, Any]]) -> list[PaperTable]:
    """Tables 2-6 of the paper, ours beside the paper's values (only rows of the paper's
    experiment: ``paper_row`` set by `thermodem.report.match.annotate`).

    None at all when the rows hold temperature paths and fill no cell of Tables 3-6 (a thermal
    cycle study): its tables.md, CSVs and terminal then show the paths, not five empty paper
    tables (Table 2, analytical, is always full)."""
    idx = index(rows)
    dem = [_table3(idx), _table4(idx), *(_difference_table(idx, m) for m in MODES)]
    if all(t.n_missing == t.n_cells for t in dem) and path_tables(rows):
        return []
    return [_table2(), *dem]


def _table2() -> PaperTable:
    M, alpha = glass_M_alpha()
    t = PaperTable(
        "table2",
        "Table 2. Analytical p_{T+ΔT} [kPa] for the regular packings (eq. 14, exact e_T, Z_T)",
        ["Packing", "ΔT [K]"],
    )
    for pk in LATTICE_ROWS:
        lat = theory.LATTICES[pk]
        P = float(theory.packing_variable(lat.e, lat.Z))
        for dT in (0, *PAPER_DT):
            cells = [
                Cell(
                    float(theory.predict(p * 1e3, dT, M, P, alpha).p_Pa) / 1e3,
                    paper_value("table2_analytical_p_kPa", pk, p, dT),
                    digits=2,
                )
                for p in PAPER_P_T
            ]
            t.rows.append(((pk.upper(), str(dT)), cells))
    return t


def _table3(idx: dict[tuple, dict[str, Any]]) -> PaperTable:
    t = PaperTable(
        "table3",
        "Table 3. DEM p_{T+ΔT} [kPa] for the regular packings (Fix; ΔT = 0: measured p_T)",
        ["Packing", "ΔT [K]"],
    )
    for pk in LATTICE_ROWS:
        for dT in (0, *PAPER_DT):
            cells = []
            for p in PAPER_P_T:
                if dT == 0:
                    r = idx.get((pk, "state", float(p), None, None))
                else:
                    r = idx.get((pk, "heat", float(p), float(dT), "fix"))
                cells.append(
                    _cell(r, "p_kPa", paper_value("table3_dem_p_kPa", pk, p, dT), digits=2)
                )
            t.rows.append(((pk.upper(), str(dT)), cells))
    return t


def _table4(idx: dict[tuple, dict[str, Any]]) -> PaperTable:
    t = PaperTable("table4", "Table 4. e_T and Z_T of the random packings", ["Packing", "quantity"])
    for pk in RANDOM_ROWS:
        for q, col, d in (("e_T", "e", 4), ("Z_T", "Z", 3)):
            cells = []
            for p in PAPER_P_T:
                r = idx.get((pk, "state", float(p), None, None))
                ref = paper_value("table4_random_state", pk, p, None)
                cells.append(_cell(r, col, ref.get(q) if ref else None, digits=d, paper_digits=d))
            t.rows.append(((pk.capitalize(), q), cells))
    return t


def _difference_table(idx: dict[tuple, dict[str, Any]], mode: str) -> PaperTable:
    """Table 5 (Fix) or 6 (Release): the differences in Δp of the random packings."""
    n = 5 if mode == "fix" else 6
    table = f"table{n}_{mode}_difference_percent"
    t = PaperTable(
        f"table{n}",
        f"Table {n}. Differences in Δp ({mode.capitalize()}) [%]",
        ["Packing", "ΔT [K]"],
        note=f"{DIFFERENCE}; {SIGN}",
    )
    for pk in RANDOM_ROWS:
        for dT in PAPER_DT:
            cells = []
            for p in PAPER_P_T:
                r = idx.get((pk, "heat", float(p), float(dT), mode))
                ref = paper_value(table, pk, p, dT)
                cells.append(_cell(r, "difference_percent", ref, digits=2, suffix="%"))
            t.rows.append(((pk.capitalize(), str(dT)), cells))
    return t


@dataclass
class PlainTable:
    """A table of strings: a title, its column heads and rows (results outside the paper)."""

    title: str
    columns: tuple[str, ...]
    rows: list[tuple[str, ...]]
    note: str = ""


def dT_label(dT: Any) -> str:
    """ΔT as printed: whole kelvin, a cooling marked as such ('-10 (cooling)')."""
    v = num(dT)
    return fmt(v, 0) + (" (cooling)" if v is not None and v < 0 else "")


STATE_COLUMNS = ("card", "sample", "p_T target [kPa]", "p_T [kPa]", "e_T", "Z_T")
HEAT_COLUMNS = ("card", "sample", "p_T [kPa]", "ΔT [K]", "mode", "p DEM [kPa]", "p eq. 14 [kPa]")


def _state_cells(r: dict[str, Any]) -> tuple[str, ...]:
    who = (str(r.get("card")), str(r.get("sample")))
    p = (fmt(r.get("p_T_target_kPa"), 0), fmt(r.get("p_kPa"), 3))
    return (*who, *p, fmt(r.get("e"), 4), fmt(r.get("Z"), 3))


def _heat_cells(r: dict[str, Any]) -> tuple[str, ...]:
    who = (str(r.get("card")), str(r.get("sample")))
    case = (fmt(r.get("p_T_kPa"), 3), dT_label(r.get("dT_K")), str(r.get("mode")))
    p = (fmt(r.get("p_kPa"), 3), fmt(r.get("p_analytical_kPa"), 3))
    return (*who, *case, *p, fmt(r.get("difference_percent"), 2, "%"))


def other_results(rows: list[dict[str, Any]]) -> list[PlainTable]:
    """Every compressed (or built) sample and every heating or cooling that fills no paper cell,
    row by row: samples not in the paper, samples named after one whose experiment is not the
    paper's, and the paper's samples at a p_T or ΔT the paper did not print."""
    others = [r for r in rows if not in_paper_cell(r)]
    states = [_state_cells(r) for r in others if r.get("stage") in ("lattice", "compress")]
    heats = [_heat_cells(r) for r in others if r.get("stage") == "heat"]
    out = []
    if states:
        out.append(
            PlainTable("Samples as compressed (or built), no paper cell", STATE_COLUMNS, states)
        )
    if heats:
        out.append(
            PlainTable(
                "Heating and cooling, no paper cell",
                (*HEAT_COLUMNS, "difference"),
                heats,
                note=f"{DIFFERENCE}; {SIGN}",
            )
        )
    return out


def _md_escape(text: str) -> str:
    return text.replace("|", "\\|")


def tables_markdown(tables: list[PaperTable], rows: list[dict[str, Any]]) -> str:
    out = [
        "# thermodem results against Morimoto, O'Sullivan & Taborda",
        "",
        "Each cell: ours | paper. — : not computed yet (no results for that cell).",
        "",
    ]
    if not tables:
        out = ["# thermodem results", ""]
    ns = sorted({c.n for t in tables for _, cells in t.rows for c in cells if c.sd is not None})
    if ns:
        out += [
            (
                "ours = mean ± standard deviation over the realisations of a cell (other seeds, same "
                f"protocol; n = {', '.join(map(str, ns))}) where there are several."
            ),
            "",
        ]
    for t in tables:
        out.append(f"## {t.title}")
        out.append("")
        head = [*t.label_columns, *(f"p_T = {p} kPa" for p in t.p_T)]
        out.append("| " + " | ".join(head) + " |")
        out.append("|" + "|".join(["---"] * len(t.label_columns) + ["---:"] * len(t.p_T)) + "|")
        for labels, cells in t.rows:
            out.append("| " + " | ".join([*labels, *(_md_escape(c.text()) for c in cells)]) + " |")
        out.append("")
        if t.n_missing:
            out.append(f"{t.n_missing} of {t.n_cells} cells not computed yet (—).")
            out.append("")
        if t.note:
            out.append(t.note)
            out.append("")
    others = other_results(rows)
    why = why_not_paper(rows)
    if others or why:
        out += ["## Results without a paper cell", ""]
        if why:
            out += [why, ""]
    for t in others:
        out += _plain_markdown(t)
    from thermodem.report.generalised import generalised_table

    gen = generalised_table(rows)
    if gen is not None:
        out += ["## Size distributions and mixtures", ""]
        out += _plain_markdown(gen)
    paths = path_tables(rows)
    if paths:
        out += ["## Temperature paths", ""]
    for t in paths:
        out += _plain_markdown(t)
    return "\n".join(out)


_LEFT = ("card", "sample", "mode", "path", "boundary", "value", "T [K]", "within ±7 %")


def _plain_markdown(t: PlainTable) -> list[str]:
    out = [f"### {t.title}", ""]
    out.append("| " + " | ".join(t.columns) + " |")
    out.append("|" + "|".join("---" if c in _LEFT else "---:" for c in t.columns) + "|")
    out += ["| " + " | ".join(_md_escape(c) for c in row) + " |" for row in t.rows]
    out.append("")
    if t.note:
        out += [t.note, ""]
    return out


def tables_csv(t: PaperTable) -> str:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    labels_head = [c.split(" [")[0] for c in t.label_columns]
    w.writerow([*labels_head, "p_T_kPa", "ours", "paper", "source", "ours_sd", "n"])
    for labels, cells in t.rows:
        for p, c in zip(t.p_T, cells, strict=True):
            w.writerow(
                [
                    *labels,
                    p,
                    "" if c.ours is None else repr(c.ours),
                    "" if c.paper is None else repr(c.paper),
                    c.source,
                    "" if c.sd is None else repr(c.sd),
                    "" if c.ours is None else c.n,
                ]
            )
    return buf.getvalue()


CSV_NAMES = {
    "table2": "table2_analytical_p_kPa.csv",
    "table3": "table3_dem_p_kPa.csv",
    "table4": "table4_random_state.csv",
    "table5": "table5_fix_difference_percent.csv",
    "table6": "table6_release_difference_percent.csv",
}


def write_tables(tables: list[PaperTable], rows: list[dict[str, Any]], out: Path) -> list[Path]:
    """tables.md and one CSV per table (long format: labels, p_T, ours, paper, source)."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    written = [out / "tables.md"]
    atomic_write_bytes(written[0], (tables_markdown(tables, rows) + "\n").encode("utf-8"))
    for t in tables:
        p = out / CSV_NAMES[t.name]
        atomic_write_bytes(p, tables_csv(t).encode("utf-8"))
        written.append(p)
    from thermodem.report.generalised import generalised_csv

    gen = generalised_csv(rows)
    if gen is not None:  # size distributions and mixtures, when the results have any
        atomic_write_bytes(out / "generalised.csv", gen.encode("utf-8"))
        written.append(out / "generalised.csv")
    for name, text in path_csv(rows).items():  # temperature paths, when the results have any
        atomic_write_bytes(out / name, text.encode("utf-8"))
        written.append(out / name)
    return written
