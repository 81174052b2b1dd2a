"""The results' rows: loading them, grouping a sample's realisations, formatting numbers.

Results are read from each folder's ``summary.json`` (written by :mod:`thermodem.runner`); every
row gains ``source`` (its folder) and the verdict of :mod:`thermodem.report.match` against the
folder's ``card.yaml`` (``paper_row``: the paper row it belongs to, or None). :func:`index` groups
the rows of one cell into one row holding their mean and standard deviation: realisations are the
samples of one paper row (other seeds, in one folder or several), or, for a sample not in the
paper, the samples of one card whose names differ only by a suffix after '.', '-' or '_'
(``quartz``, ``quartz.b``). Shared by the tables, the figures and the terminal display; a missing
value prints as "—".
"""

from __future__ import annotations

import json
import math
import os
import statistics
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

from thermodem.report.match import annotate, base_name, folder_card

MISSING = "—"


def num(x: Any) -> float | None:
    """``x`` as a finite float, or None (missing, not a number, a bool, inf or nan)."""
    if x is None or isinstance(x, bool):
        return None
    try:
        v = float(x)
    except (TypeError, ValueError):
        return None
    return v if math.isfinite(v) else None


def fmt(x: Any, digits: int, suffix: str = "") -> str:
    """``x`` with ``digits`` decimals and ``suffix``, or "—" where it is not a finite number."""
    v = num(x)
    return MISSING if v is None else f"{v:.{digits}f}{suffix}"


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


def load_rows(
    folders: Iterable[str | os.PathLike[str]] | Mapping[str, Path] | str | os.PathLike[str],
) -> list[dict[str, Any]]:
    """Every summary row of the folders, each with ``source`` (the folder) and the verdict of
    `thermodem.report.match.annotate` from the folder's ``card.yaml``. ``folders``: paths, one
    path, or a mapping name -> folder (``RunOutcome.folders``)."""
    if isinstance(folders, Mapping):
        folders = list(folders.values())
    elif isinstance(folders, str | os.PathLike):
        folders = [folders]
    rows: list[dict[str, Any]] = []
    for folder in folders:
        data = json.loads((Path(folder) / "summary.json").read_text(encoding="utf-8"))
        mine = [{**r, "source": str(folder)} for r in data.get("rows", [])]
        rows.extend(annotate(mine, folder_card(Path(folder))))
    return rows


def mean_sd(values: list[Any]) -> tuple[float | None, float | None]:
    """Mean and sample standard deviation of the numbers among ``values`` (a realisation
    group's); (None, None) without any, sd None for one."""
    vals = [v for v in (num(x) for x in values) if v is not None]
    if not vals:
        return None, None
    return statistics.fmean(vals), statistics.stdev(vals) if len(vals) > 1 else None


def group(r: dict[str, Any]) -> str:
    """The realisation group of row ``r``: its paper row as the paper prints it (Dense, FCC) or,
    for a sample not compared with the paper, ``<card>/<sample without suffix>``."""
    name = r.get("paper_row")
    if name is not None:
        return name.upper() if len(name) <= 3 else name.capitalize()
    return f"{r.get('card')}/{base_name(str(r.get('sample', '')))}"


ENSEMBLE_COLUMNS = ("p_kPa", "e", "Z", "difference_percent")


def index(rows: list[dict[str, Any]], by_group: bool = False) -> dict[tuple, dict[str, Any]]:
    """(paper row, stage kind, p_T target, dT, mode) -> the summary row, for the rows compared
    with the paper; with ``by_group`` every row, keyed by its :func:`group` instead. Several
    realisations of one cell (other seeds: other folders, or samples 'dense.b', ...) -> one row
    holding their mean in ENSEMBLE_COLUMNS, with ``<col>_sd`` (sample standard deviation) and
    ``n``. Stage kind: "heat" or "state" (the compressed or built sample); the segments of
    temperature paths are not indexed here (:mod:`thermodem.report.cycles` groups them)."""
    groups: dict[tuple, list[dict[str, Any]]] = {}
    for r in rows:
        name = group(r) if by_group else r.get("paper_row")
        if name is None or r.get("stage") == "segment":
            continue  # a path's segments: thermodem.report.cycles
        stage = "heat" if r.get("stage") == "heat" else "state"
        key = (name, stage, num(r.get("p_T_target_kPa")), num(r.get("dT_K")), r.get("mode"))
        groups.setdefault(key, []).append(r)
    return {k: _combine(v) for k, v in groups.items()}


def _combine(rs: list[dict[str, Any]]) -> dict[str, Any]:
    out = dict(rs[0])
    out["n"] = len(rs)
    if len(rs) == 1:
        return out
    out["source"] = ", ".join(sorted({str(r.get("source", "")) for r in rs}))
    for col in ENSEMBLE_COLUMNS:
        vals = [v for v in (num(r.get(col)) for r in rs) if v is not None]
        if vals:
            out[col] = statistics.fmean(vals)
            out[f"{col}_sd"] = statistics.stdev(vals) if len(vals) > 1 else None
    return out
