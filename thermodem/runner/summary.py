"""Summaries: a card's records flattened into one table, ``summary.json`` and ``summary.csv``.

:func:`summary_rows` makes one row per (sample, stage) with a record: every observable (the stress
tensor spread into ``sigma_xx_kPa`` ...), and for heating rows the eq. (14) prediction from the
sample's measured p_T, e_T, Z_T beside the DEM's dp; segment rows of a temperature path carry
the path's name, the segment's number and, where the segment ends at T_0, the number of the full
cycle it completes (``cycle_end``). :func:`write_summary` writes the rows as JSON
(with units) and CSV (floats as ``repr``: exact round trip), both atomically; the CSV's columns
start with :data:`_FIRST_COLUMNS`.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

import thermodem
from thermodem.runner.graph import Task
from thermodem.runner.store import RESULTS_FORMAT, atomic_write_json, atomic_write_text

if TYPE_CHECKING:
    from thermodem.card import ExperimentCard

_AXES = "xyz"


def _flatten(obs: dict[str, Any]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for k, v in obs.items():
        if k == "sigma_kPa" and isinstance(v, list):
            for a in range(3):
                for b in range(3):
                    out[f"sigma_{_AXES[a]}{_AXES[b]}_kPa"] = v[a][b]
        else:
            out[k] = v
    return out


def summary_rows(
    card: ExperimentCard, tasks: list[Task], records: dict[str, dict[str, Any]]
) -> list[dict[str, Any]]:
    """One row per (sample, stage) of the card with a record: every observable, and for heating
    rows the analytical eq. (14) value from the sample's measured p_T, e_T, Z_T and the difference
    (dp_analytical - dp_DEM) / dp_DEM [%] with dp_DEM = p_heated - p_T measured."""
    from thermodem import generalise, theory

    kinds = {s.name: s.packing.kind for s in card.samples}
    dump = card.model_dump(mode="json")
    dists = generalise.distributions(dump)  # the samples with a generalised prediction
    rows: list[dict[str, Any]] = []
    for t in tasks:
        rec = records.get(t.key)
        if rec is None:
            continue
        obs = rec["observables"]
        row: dict[str, Any] = {
            "card": card.name,
            "sample": t.sample,
            "packing": kinds[t.sample],
            "stage": t.kind,
            "p_T_target_kPa": t.p_T_kPa,
            "dT_K": t.dT_K,
            "mode": t.mode,
            "n_particles": rec.get("n_particles"),
        }
        row.update(_flatten(obs))
        if t.kind == "heat":
            parent = records.get(t.parent or "")
            p_T = rec["p_T_ref_Pa"]
            row["p_T_Pa"] = p_T
            row["p_T_kPa"] = p_T / 1e3
            if parent is not None:
                e_T = parent["observables"]["e"]
                Z_T = parent["observables"]["Z"]
                row["e_T"] = e_T
                row["Z_T"] = Z_T
                row["p_T_stage_kPa"] = parent["observables"]["p_kPa"]
                P = float(theory.packing_variable(e_T, Z_T))
                # eq. (14) from the measured state (generalised for a temperature table; a
                # mixture's with the solid-volume means of M and alpha: theory_mix.mean_values)
                pred = _eq14(card, dists.get(t.sample), p_T, t.dT_K, P)
                row["p_analytical_kPa"] = float(pred.p_Pa) / 1e3
                row["dp_analytical_kPa"] = float(pred.dp_Pa) / 1e3
                dp = obs["dp_kPa"]
                row["difference_percent"] = (
                    (row["dp_analytical_kPa"] - dp) / dp * 100.0 if dp != 0 else None
                )
                if t.sample in dists:  # T8 or T28 and its difference, as columns
                    args = (dists[t.sample], dump["material"], p_T, t.dT_K, P, dp)
                    row.update(generalise.columns(*args))
        if t.kind == "segment":
            row.update(_segment_columns(card, t, rec))
        row["wall_s"] = rec.get("wall_s")
        row["key"] = t.key
        row["parent"] = t.parent
        rows.append(row)
    return rows


def _eq14(card: ExperimentCard, dist: Any, p_T: float, dT: float, P: float) -> Any:
    """Eq. (14) for a heating row: the card's material, or for a mixture (``dist``, the
    sample's entry of ``generalise.distributions``) its mean values."""
    from thermodem import theory
    from thermodem.species import Mixture
    from thermodem.theory_mix import mean_values

    if not isinstance(dist, Mixture):
        return card.material.heated_stress(p_T, dT, P)
    M, alpha = mean_values(dist.components())
    return theory.predict(p_T, dT, M, P, alpha)


def _segment_columns(card: ExperimentCard, t: Task, rec: dict[str, Any]) -> dict[str, Any]:
    """A segment row's own columns: path, segment, T_start_K / T_end_K, p_T_Pa (the reference
    of its dp), volume_T_m3 and ``cycle_end``: n when the segment ends the path's n-th return to
    T_0 (a full cycle), else None."""
    path = next(p for p in card.paths if p.name == t.path)
    k = t.segment or 0
    cycle = path.temperatures()[:k].count(0.0) if t.T_end_K == 0.0 else None
    return {
        "path": t.path,
        "segment": t.segment,
        "T_start_K": t.T_start_K,
        "T_end_K": t.T_end_K,
        "p_T_Pa": rec.get("p_T_ref_Pa"),
        "volume_T_m3": rec.get("volume_T_m3"),
        "cycle_end": cycle,
    }


_FIRST_COLUMNS = [
    "card",
    "sample",
    "packing",
    "stage",
    "p_T_target_kPa",
    "dT_K",
    "mode",
    "n_particles",
    "p_kPa",
    "e",
    "Z",
    "Z_mech",
    "p_T_kPa",
    "e_T",
    "Z_T",
    "dp_kPa",
    "p_analytical_kPa",
    "dp_analytical_kPa",
    "difference_percent",
    "dp_generalised_kPa",
    "difference_generalised_percent",
    "path",
    "segment",
    "T_start_K",
    "T_end_K",
    "cycle_end",
]


def _csv_value(v: Any) -> str:
    if v is None:
        return ""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return repr(v)  # exact round trip
    return str(v)


def write_summary(folder: Path, card: ExperimentCard, rows: list[dict[str, Any]]) -> None:
    import csv
    import io

    cols = [c for c in _FIRST_COLUMNS if any(c in r for r in rows)]
    rest = sorted({k for r in rows for k in r} - set(cols) - {"wall_s", "key", "parent"})
    cols += rest + ["wall_s", "key", "parent"]
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(cols)
    for r in rows:
        w.writerow([_csv_value(r.get(c)) for c in cols])
    atomic_write_json(
        folder / "summary.json",
        {
            "card": card.name,
            "thermodem": thermodem.__version__,
            "results_format": RESULTS_FORMAT,
            "units": {
                "stress": "kPa (p_T_Pa: Pa)",
                "temperature": "K",
                "time": "s",
                "difference_percent": "(dp_analytical - dp_DEM) / dp_DEM * 100",
            },
            "columns": cols,
            "rows": rows,
        },
    )
    atomic_write_text(folder / "summary.csv", buf.getvalue())
