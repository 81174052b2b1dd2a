"""The paper's Tables 2-6 and Fig. 1 from results folders, the run's live display and summary.

Results are read from each folder's ``summary.json`` (written by :mod:`thermodem.runner`). Sample
names map to the paper's rows: ``dense``, ``medium``, ``loose``, ``fcc``, ``sc`` (case-insensitive);
other samples are listed in their own section. Every cell reads "ours | paper"; a cell without
results reads "—". The analytical value beside a DEM value is eq. (14) evaluated from the sample's
own measured p_T, e_T and Z_T; a difference is (dp_analytical - dp_DEM) / dp_DEM in percent with
dp_DEM = p_{T+dT} - p_T measured (Tables 5 and 6).

Light on import: numpy, rich, the theory and the reference tables; matplotlib only for the figure.
"""

from __future__ import annotations

import contextlib
import csv
import io
import json
import math
import os
import secrets
import statistics
import time
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Self

from thermodem import theory
from thermodem.reference import paper

__all__ = [
    "PAPER_ROWS",
    "Cell",
    "PaperTable",
    "RunDisplay",
    "build_tables",
    "figure",
    "load_rows",
    "paper_name",
    "results_folders",
    "run_summary",
    "write_tables",
]

PAPER_ROWS = ("fcc", "sc", "dense", "medium", "loose")
LATTICE_ROWS = ("fcc", "sc")
RANDOM_ROWS = ("dense", "medium", "loose")
PAPER_P_T = (10, 100, 1000)
PAPER_DT = (1, 10, 50)
MISSING = "—"


def paper_name(sample: str) -> str | None:
    """The paper's row of a sample name (fcc, sc, dense, medium, loose; any case), or None. A
    suffix after '.', '-' or '_' names another realisation of the same row: 'dense.b' is Dense."""
    key = sample.strip().lower()
    for sep in ".-_":
        key = key.split(sep, 1)[0]
    return key if key in PAPER_ROWS else None


def _int_key(x: float | None) -> int | None:
    if x is None:
        return None
    return int(x) if float(x).is_integer() else None


def _paper_value(table: str, row: str | None, p_T: float | None, dT: float | None) -> Any:
    """The paper's value in ``table`` (a key of paper.yaml) or None."""
    if row is None:
        return None
    data = paper().get(table, {}).get(row)
    if data is None:
        return None
    cell = data.get(_int_key(p_T))
    if cell is None or dT is None:
        return cell
    return cell.get(_int_key(dT))


def _num(x: Any) -> float | None:
    if x is None or isinstance(x, bool):
        return None
    try:
        v = float(x)
    except (TypeError, ValueError):
        return None
    return v if math.isfinite(v) else None


def _fmt(x: Any, digits: int, suffix: str = "") -> str:
    v = _num(x)
    return MISSING if v is None else f"{v:.{digits}f}{suffix}"


# --------------------------------------------------------------------------------------------------
# loading results
# --------------------------------------------------------------------------------------------------


def results_folders(paths: Iterable[Path] | None = None, root: Path | None = None) -> list[Path]:
    """The results folders named (a folder with summary.json, or a root holding such folders),
    or, by default, every folder under ``root`` (default ``results/``) that has a summary."""
    paths = list(paths or [])
    if not paths:
        paths = [Path(root) if root is not None else Path("results")]
    out: list[Path] = []
    for p in paths:
        p = Path(p)
        if (p / "summary.json").is_file():
            out.append(p)
        elif p.is_dir():
            out.extend(sorted(q for q in p.iterdir() if (q / "summary.json").is_file()))
    seen: set[Path] = set()
    unique = []
    for p in out:
        r = p.resolve()
        if r not in seen:
            seen.add(r)
            unique.append(p)
    return unique


def load_rows(folders: Iterable[Path]) -> list[dict[str, Any]]:
    """Every summary row of the folders, each with ``source`` (the folder)."""
    rows: list[dict[str, Any]] = []
    for folder in folders:
        data = json.loads((Path(folder) / "summary.json").read_text(encoding="utf-8"))
        for r in data.get("rows", []):
            r = dict(r)
            r["source"] = str(folder)
            rows.append(r)
    return rows


# --------------------------------------------------------------------------------------------------
# the paper's tables
# --------------------------------------------------------------------------------------------------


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
        ours = _fmt(self.ours, self.digits, self.suffix)
        if self.sd is not None and self.ours is not None:
            ours = f"{_fmt(self.ours, self.digits)} ± {_fmt(self.sd, self.digits, self.suffix)}"
        return f"{ours}{sep}{_fmt(self.paper, self.paper_digits, self.suffix)}"


def _cell(r: dict[str, Any] | None, col: str, paper: Any, **fmt: Any) -> Cell:
    """The cell of summary row ``r`` (an `_index` row: a mean if n > 1) for column ``col``."""
    if r is None:
        return Cell(None, paper, **fmt)
    return Cell(
        _num(r.get(col)), paper, source=r.get("source", ""), sd=_num(r.get(f"{col}_sd")),
        n=int(r.get("n", 1)), **fmt,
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


ENSEMBLE_COLUMNS = ("p_kPa", "e", "Z", "difference_percent")


def _index(rows: list[dict[str, Any]]) -> dict[tuple, dict[str, Any]]:
    """(paper row, stage kind, p_T target, dT, mode) -> the summary row; several realisations of
    one cell (other seeds: other folders, or samples 'dense.b', ...) -> one row holding their
    mean in ENSEMBLE_COLUMNS, with ``<col>_sd`` (sample standard deviation) and ``n``."""
    groups: dict[tuple, list[dict[str, Any]]] = {}
    for r in rows:
        name = paper_name(str(r.get("sample", "")))
        if name is None:
            continue
        stage = "heat" if r.get("stage") == "heat" else "state"
        key = (name, stage, _num(r.get("p_T_target_kPa")), _num(r.get("dT_K")), r.get("mode"))
        groups.setdefault(key, []).append(r)
    return {k: _combine(v) for k, v in groups.items()}


def _combine(rs: list[dict[str, Any]]) -> dict[str, Any]:
    out = dict(rs[0])
    out["n"] = len(rs)
    if len(rs) == 1:
        return out
    out["source"] = ", ".join(sorted({str(r.get("source", "")) for r in rs}))
    for col in ENSEMBLE_COLUMNS:
        vals = [v for v in (_num(r.get(col)) for r in rs) if v is not None]
        if vals:
            out[col] = statistics.fmean(vals)
            out[f"{col}_sd"] = statistics.stdev(vals) if len(vals) > 1 else None
    return out


def _glass_M_alpha() -> tuple[float, float]:
    mat = paper()["material"]
    return float(theory.material_variable(mat["G_Pa"], mat["nu"])), float(mat["alpha_per_K"])


def build_tables(rows: list[dict[str, Any]]) -> list[PaperTable]:
    """Tables 2-6 of the paper, ours beside the paper's values."""
    idx = _index(rows)
    M, alpha = _glass_M_alpha()
    tables = []

    t2 = PaperTable(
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
                    _paper_value("table2_analytical_p_kPa", pk, p, dT),
                    digits=2,
                )
                for p in PAPER_P_T
            ]
            t2.rows.append(((pk.upper(), str(dT)), cells))
    tables.append(t2)

    t3 = PaperTable(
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
                    _cell(r, "p_kPa", _paper_value("table3_dem_p_kPa", pk, p, dT), digits=2)
                )
            t3.rows.append(((pk.upper(), str(dT)), cells))
    tables.append(t3)

    t4 = PaperTable(
        "table4", "Table 4. e_T and Z_T of the random packings", ["Packing", "quantity"]
    )
    for pk in RANDOM_ROWS:
        for q, col, d in (("e_T", "e", 4), ("Z_T", "Z", 3)):
            cells = []
            for p in PAPER_P_T:
                r = idx.get((pk, "state", float(p), None, None))
                ref = _paper_value("table4_random_state", pk, p, None)
                cells.append(_cell(r, col, ref.get(q) if ref else None, digits=d, paper_digits=d))
            t4.rows.append(((pk.capitalize(), q), cells))
    tables.append(t4)

    for name, mode, table, title in (
        ("table5", "fix", "table5_fix_difference_percent", "Table 5. Differences in Δp (Fix) [%]"),
        (
            "table6",
            "release",
            "table6_release_difference_percent",
            "Table 6. Differences in Δp (Release) [%]",
        ),
    ):
        t = PaperTable(
            name,
            title,
            ["Packing", "ΔT [K]"],
            note="difference = (Δp_analytical − Δp_DEM) / Δp_DEM, Δp_DEM = p_{T+ΔT} − p_T "
            "measured; eq. (14) from the sample's measured p_T, e_T, Z_T",
        )
        for pk in RANDOM_ROWS:
            for dT in PAPER_DT:
                cells = []
                for p in PAPER_P_T:
                    r = idx.get((pk, "heat", float(p), float(dT), mode))
                    cells.append(
                        _cell(
                            r, "difference_percent", _paper_value(table, pk, p, dT), digits=2,
                            suffix="%",
                        )
                    )  # fmt: skip
                t.rows.append(((pk.capitalize(), str(dT)), cells))
        tables.append(t)
    return tables


def _other_rows(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    return [
        r for r in rows if paper_name(str(r.get("sample", ""))) is None and r.get("stage") == "heat"
    ]


def _md_escape(text: str) -> str:
    return text.replace("|", "\\|")


def tables_markdown(tables: list[PaperTable], rows: list[dict[str, Any]]) -> str:
    out = [
        "# thermodem results against Morimoto, O'Sullivan & Taborda",
        "",
        "Each cell: ours | paper. — : not computed yet (no results for that cell).",
        "",
    ]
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
    other = _other_rows(rows)
    if other:
        out.append("## Samples not in the paper")
        out.append("")
        out.append(
            "| card | sample | p_T [kPa] | ΔT [K] | mode | p DEM [kPa] | p eq. 14 [kPa] | difference |"
        )
        out.append("|---|---|---:|---:|---|---:|---:|---:|")
        for r in other:
            out.append(
                f"| {r.get('card')} | {r.get('sample')} | {_fmt(r.get('p_T_kPa'), 3)} | "
                f"{_fmt(r.get('dT_K'), 0)} | {r.get('mode')} | {_fmt(r.get('p_kPa'), 3)} | "
                f"{_fmt(r.get('p_analytical_kPa'), 3)} | "
                f"{_fmt(r.get('difference_percent'), 2, '%')} |"
            )
        out.append("")
    return "\n".join(out)


def _atomic_write(path: Path, data: bytes) -> None:
    from thermodem.runner import atomic_write_bytes

    atomic_write_bytes(path, data)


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
    _atomic_write(written[0], (tables_markdown(tables, rows) + "\n").encode("utf-8"))
    for t in tables:
        p = out / CSV_NAMES[t.name]
        _atomic_write(p, tables_csv(t).encode("utf-8"))
        written.append(p)
    return written


def rich_tables(tables: list[PaperTable]) -> Any:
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
    return Group(*parts)


# --------------------------------------------------------------------------------------------------
# Fig. 1
# --------------------------------------------------------------------------------------------------

COLOURS = {"dense": "tab:blue", "medium": "tab:orange", "loose": "tab:green"}


def figure_data(rows: list[dict[str, Any]], p_T: float = 100.0) -> dict[str, Any]:
    """What Fig. 1 plots, per density: ours (analytical curve from the measured state, DEM points
    for Fix and Release) and the paper's (eq. 14 from Table 4; DEM points recovered from Tables
    4-6 as p_T + dp_analytical / (1 + difference))."""
    idx = _index(rows)
    M, alpha = _glass_M_alpha()
    dTs = [i * 0.5 for i in range(101)]  # 0 ... 50 K
    data: dict[str, Any] = {"p_T_kPa": p_T, "dT_K": dTs, "samples": {}}
    for pk in RANDOM_ROWS:
        entry: dict[str, Any] = {}
        st = idx.get((pk, "state", float(p_T), None, None))
        if st is not None and _num(st.get("e")) is not None:
            P = float(theory.packing_variable(st["e"], st["Z"]))
            p0 = float(st["p_kPa"]) * 1e3
            entry["analytical_ours"] = [
                float(theory.predict(p0, dT, M, P, alpha).p_Pa) / 1e3 for dT in dTs
            ]
        for mode in ("fix", "release"):
            pts = []
            for (name, stage, p, dT, m), r in idx.items():
                if name == pk and stage == "heat" and p == float(p_T) and m == mode:
                    pts.append((dT, float(r["p_kPa"])))
            if st is not None and pts:
                pts.append((0.0, float(st["p_kPa"])))
            entry[f"dem_{mode}"] = sorted(pts)
        ref = _paper_value("table4_random_state", pk, p_T, None)
        if ref is not None:
            P = float(theory.packing_variable(ref["e_T"], ref["Z_T"]))
            entry["analytical_paper_state"] = [
                float(theory.predict(p_T * 1e3, dT, M, P, alpha).p_Pa) / 1e3 for dT in dTs
            ]
            for mode, table in (
                ("fix", "table5_fix_difference_percent"),
                ("release", "table6_release_difference_percent"),
            ):
                pts = []
                for dT in PAPER_DT:
                    diff = _paper_value(table, pk, p_T, dT)
                    if diff is None:
                        continue
                    dp_ana = float(theory.predict(p_T * 1e3, dT, M, P, alpha).dp_Pa) / 1e3
                    pts.append((float(dT), p_T + dp_ana / (1.0 + diff / 100.0)))
                entry[f"paper_{mode}"] = pts
        data["samples"][pk] = entry
    return data


def figure(rows: list[dict[str, Any]], out: Path, p_T: float = 100.0) -> tuple[list[Path], dict]:
    """Fig. 1: analytical and DEM p_{T+ΔT} against ΔT at p_T (default 100 kPa), Dense / Medium /
    Loose, Fix and Release; written as fig1.png and fig1.pdf. Returns (paths, plotted data)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    data = figure_data(rows, p_T)
    fig, axes = plt.subplots(1, 2, figsize=(10, 5.2), sharey=True, layout="constrained")
    handles: dict[str, Any] = {}
    for ax, mode in zip(axes, ("fix", "release"), strict=True):
        for pk, entry in data["samples"].items():
            c = COLOURS[pk]
            curves = [
                ("analytical_ours", {"ls": "-", "lw": 1.5}, f"{pk}: eq. 14, our e_T, Z_T"),
                ("analytical_paper_state", {"ls": ":", "lw": 1.0}, f"{pk}: eq. 14, Table 4"),
            ]
            for name, style, label in curves:
                if name in entry:
                    (h,) = ax.plot(data["dT_K"], entry[name], color=c, **style)
                    handles.setdefault(label, h)
            marks = [
                (f"dem_{mode}", {"marker": "o", "ms": 6}, f"{pk}: DEM, ours"),
                (
                    f"paper_{mode}",
                    {"marker": "s", "ms": 7, "mfc": "none"},
                    f"{pk}: DEM, paper (from Tables 4-6)",
                ),
            ]
            for name, style, label in marks:
                pts = entry.get(name, [])
                if pts:
                    x, y = zip(*pts, strict=True)
                    (h,) = ax.plot(x, y, ls="none", color=c, **style)
                    handles.setdefault(label, h)
        ax.set_title(rf"{mode.capitalize()}, $p_T$ = {p_T:g} kPa")
        ax.set_xlabel(r"$\Delta T$ [K]")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel(r"$p_{T+\Delta T}$ [kPa]")
    if handles:
        fig.legend(
            list(handles.values()),
            list(handles),
            loc="outside lower center",
            ncol=3,
            fontsize=7,
            frameon=False,
        )
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for ext in ("png", "pdf"):
        target = out / f"fig1.{ext}"
        tmp = target.with_name(f".{target.name}.{os.getpid()}.{secrets.token_hex(4)}.tmp")
        try:
            # no creation date in the PDF: the same results give the same bytes
            meta = {"CreationDate": None} if ext == "pdf" else {}
            fig.savefig(tmp, format=ext, dpi=150, metadata=meta)
            os.replace(tmp, target)
        finally:
            with contextlib.suppress(FileNotFoundError):
                os.unlink(tmp)
        paths.append(target)
    plt.close(fig)
    return paths, data


# --------------------------------------------------------------------------------------------------
# the run: live display and summary
# --------------------------------------------------------------------------------------------------


class RunDisplay:
    """Rich live view of a run: one line per running task (stage, p, target, e, Z, steps, time);
    a line per finished task. Without a terminal only the finished lines are printed."""

    def __init__(self, console: Any) -> None:
        self.console = console
        self.running: dict[str, dict[str, Any]] = {}
        self.live = None
        self.n_done = 0
        self.n_cached = 0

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
        return self

    def __exit__(self, *exc: object) -> None:
        if self.live is not None:
            self.live.__exit__(*exc)
            self.live = None

    def _render(self) -> Any:
        from rich.table import Table
        from rich.text import Text

        t = Table(box=None, pad_edge=False, show_edge=False)
        for c in ("running stage", "p [kPa]", "target [kPa]", "e", "Z", "steps", "time"):
            t.add_column(Text(c), justify="left" if c == "running stage" else "right")
        now = time.monotonic()
        for info in self.running.values():
            pr = info.get("progress", {})
            t.add_row(
                Text(info["label"]),
                _fmt(pr.get("p_kPa"), 3),
                _fmt(pr.get("target_kPa"), 3),
                _fmt(pr.get("e"), 4),
                _fmt(pr.get("Z"), 3),
                str(pr.get("steps", "")),
                f"{now - info['t0']:.0f} s",
            )
        t.caption = Text(f"{self.n_done} computed, {self.n_cached} already done")
        return t

    def event(self, kind: str, info: dict[str, Any]) -> None:
        key = info.get("key", "")
        if kind == "start":
            self.running[key] = {"label": info["label"], "t0": time.monotonic()}
        elif kind == "progress":
            if key in self.running:
                self.running[key]["progress"] = info
        elif kind == "done":
            self.running.pop(key, None)
            self.n_done += 1
            o = info.get("observables", {})
            extra = ""
            if "dp_kPa" in o:
                extra = f"  dp {_fmt(o.get('dp_kPa'), 4)} kPa"
            self.console.print(
                f"done  {info['label']}: p {_fmt(o.get('p_kPa'), 4)} kPa{extra}  "
                f"e {_fmt(o.get('e'), 4)}  Z {_fmt(o.get('Z'), 3)}  "
                f"{o.get('steps', 0)} steps  {info.get('wall_s', 0.0):.1f} s",
                markup=False,
                soft_wrap=True,
            )
        elif kind == "failed":
            self.running.pop(key, None)
            self.console.print(
                f"FAILED {info['label']}: {info.get('error')}", markup=False, soft_wrap=True
            )
        elif kind in ("cached", "copied"):
            self.n_cached += 1
        if self.live is not None:
            self.live.refresh()


def run_summary(card_name: str, rows: list[dict[str, Any]]) -> Any:
    """The card's slice of Tables 3-6: the compressed states (ours | Table 4) and every heating
    case with the DEM value, eq. (14) from the measured state, and the paper's value."""
    from rich.console import Group
    from rich.table import Table
    from rich.text import Text

    states = [r for r in rows if r.get("stage") in ("compress", "lattice")]
    heats = [r for r in rows if r.get("stage") == "heat"]
    a = Table(
        title=Text(f"{card_name}: compressed samples (ours | paper, Table 4)"), title_justify="left"
    )
    for c in ("sample", "p_T target [kPa]", "p_T [kPa]", "e_T", "Z_T", "Z_mech", "steps"):
        a.add_column(Text(c), justify="left" if c == "sample" else "right")
    for r in states:
        pk = paper_name(r["sample"])
        ref = (
            _paper_value("table4_random_state", pk, r.get("p_T_target_kPa"), None)
            if pk in RANDOM_ROWS
            else None
        )
        a.add_row(
            Text(r["sample"]),
            _fmt(r.get("p_T_target_kPa"), 0),
            _fmt(r.get("p_kPa"), 3),
            Text(f"{_fmt(r.get('e'), 4)} | {_fmt(ref.get('e_T') if ref else None, 4)}"),
            Text(f"{_fmt(r.get('Z'), 3)} | {_fmt(ref.get('Z_T') if ref else None, 3)}"),
            _fmt(r.get("Z_mech"), 3),
            str(r.get("steps", "")),
        )
    b = Table(
        title=Text(
            f"{card_name}: heating. p eq14: eq. (14) from the measured p_T, e_T, Z_T; "
            "diff = (Δp_eq14 − Δp_DEM)/Δp_DEM; paper: Table 3 (p), Tables 5/6 (diff)"
        ),
        title_justify="left",
    )
    for c in (
        "sample",
        "p_T [kPa]",
        "ΔT [K]",
        "mode",
        "p DEM",
        "p eq14",
        "p paper",
        "Δp DEM",
        "diff",
        "diff paper",
    ):
        b.add_column(Text(c), justify="left" if c in ("sample", "mode") else "right")
    for r in heats:
        pk = paper_name(r["sample"])
        p_T, dT, mode = r.get("p_T_target_kPa"), r.get("dT_K"), r.get("mode")
        paper_p = (
            _paper_value("table3_dem_p_kPa", pk, p_T, dT)
            if pk in LATTICE_ROWS and mode == "fix"
            else None
        )
        table = {
            "fix": "table5_fix_difference_percent",
            "release": "table6_release_difference_percent",
        }[mode]
        paper_d = _paper_value(table, pk, p_T, dT) if pk in RANDOM_ROWS else None
        b.add_row(
            Text(r["sample"]),
            _fmt(r.get("p_T_kPa"), 3),
            _fmt(dT, 0),
            Text(str(mode)),
            _fmt(r.get("p_kPa"), 3),
            _fmt(r.get("p_analytical_kPa"), 3),
            _fmt(paper_p, 1),
            _fmt(r.get("dp_kPa"), 4),
            _fmt(r.get("difference_percent"), 2, "%"),
            _fmt(paper_d, 1, "%"),
        )
    b.caption = Text("stresses in kPa")
    return Group(a, b)
