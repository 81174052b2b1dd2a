"""The paper's Tables 2-6 and Fig. 1 from results folders, the run's live display and summary.

Split by concept:

- :mod:`~thermodem.report.match`: the paper's side: its rows and values, and whether a result's
  experiment (material, packing, protocol) is the paper's, so that it may meet a paper cell;
- :mod:`~thermodem.report.rows`: reading ``summary.json`` rows (with that verdict from the
  folder's ``card.yaml``), grouping a cell's realisations (mean ± sd), number formatting;
- :mod:`~thermodem.report.tables`: Tables 2-6 (:func:`build_tables`), every other result
  (:func:`other_results`), ``tables.md`` and the CSVs;
- :mod:`~thermodem.report.figures`: Fig. 1 of any results (:func:`figure`, matplotlib only when
  drawing; :class:`NothingToDraw` when there is nothing; :func:`every_figure`: Fig. 1 and the
  paths' figure);
- :mod:`~thermodem.report.cycles` / :mod:`~thermodem.report.cycles_plot`: temperature paths
  (per-segment tables, the value after each full cycle, the loops figure);
- :mod:`~thermodem.report.display`: the terminal (:class:`RunDisplay`, :func:`run_summary`,
  :func:`rich_tables`).

The names used by the CLI and the tests are re-exported here, so ``from thermodem import report;
report.build_tables(report.load_rows(folders))`` reads as before. Light on import: numpy, the
theory and the reference tables; rich and matplotlib only inside the functions that need them.
"""

from __future__ import annotations

from thermodem.report.display import RunDisplay, rich_tables, run_summary
from thermodem.report.figures import NothingToDraw, every_figure, figure, figure_data
from thermodem.report.match import PAPER_ROWS, annotate, paper_name, why_not_paper
from thermodem.report.rows import load_rows, results_folders
from thermodem.report.tables import (
    CSV_NAMES,
    Cell,
    PaperTable,
    build_tables,
    other_results,
    tables_csv,
    tables_markdown,
    write_tables,
)

__all__ = [
    "CSV_NAMES",
    "PAPER_ROWS",
    "Cell",
    "NothingToDraw",
    "PaperTable",
    "RunDisplay",
    "annotate",
    "build_tables",
    "every_figure",
    "figure",
    "figure_data",
    "load_rows",
    "other_results",
    "paper_name",
    "results_folders",
    "rich_tables",
    "run_summary",
    "tables_csv",
    "tables_markdown",
    "why_not_paper",
    "write_tables",
]
