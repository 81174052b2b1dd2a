"""The ``thermodem`` command line: thin typer commands; the work lives in the modules they import.

Heavy modules are imported inside the command functions, so ``thermodem predict`` loads neither
numba nor h5py (tests/test_cli_predict.py checks ``sys.modules``). Add new commands the same way:
parse options, import inside the function, call, print.

Help manners (tests/test_cli_manners.py): ``-h`` works everywhere; every option has a ``metavar``
that says what to give (``KPA``, ``DIR``), never a type name (``_Command`` drops typer's
``<list[Path]>`` from arguments); every command's help ends with an ``Examples:`` paragraph
(kept as typed by click's ``\\b`` marker); tools for developers of the method go to the
``For method developers`` section of ``thermodem -h`` (``rich_help_panel``, listed by
``_Group``).

Longer than ~500 lines on purpose: every option is declared with its help text beside it, one
function per command; the logic behind them lives in the modules they import.
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Annotated

import typer
from typer.core import TyperCommand, TyperGroup

DEVELOPERS = "For method developers"


class _Group(TyperGroup):
    """The command list of ``thermodem -h``, one section per ``rich_help_panel`` (plain text)."""

    def format_commands(self, ctx, formatter) -> None:
        sections: dict[str, list[tuple[str, str]]] = {}
        width = formatter.width - 6 - max(len(n) for n in self.list_commands(ctx))
        for name in self.list_commands(ctx):
            cmd = self.get_command(ctx, name)
            if cmd is None or cmd.hidden:
                continue
            panel = getattr(cmd, "rich_help_panel", None) or "Commands"
            sections.setdefault(panel, []).append((name, cmd.get_short_help_str(width)))
        for panel in sorted(sections, key=lambda p: p != "Commands"):
            with formatter.section(panel):
                formatter.write_dl(sections[panel])


class _Command(TyperCommand):
    """A command whose help names its arguments by their metavar only (no ``<list[Path]>``)."""

    def format_options(self, ctx, formatter) -> None:
        args, opts = [], []
        for param in self.get_params(ctx):
            record = param.get_help_record(ctx)
            if record is None:
                continue
            if param.param_type_name == "argument":
                name = param.metavar or param.name.upper()
                args.append((name + ("..." if param.nargs != 1 else ""), record[1]))
            else:
                opts.append(record)
        for title, rows in (("Arguments", args), ("Options", opts)):
            if rows:
                with formatter.section(title):
                    formatter.write_dl(rows)


class _App(typer.Typer):
    """typer.Typer whose commands are ``_Command`` unless they say otherwise."""

    def command(self, *args, cls=None, **kwargs):
        return super().command(*args, cls=cls or _Command, **kwargs)


app = _App(
    name="thermodem",
    help="Thermally induced stress in granular materials: eq. (14) of Morimoto et al. and DEM "
    "checks. Units on the command line: stresses in kPa, temperatures in K, G in GPa, alpha in "
    "1/K; cards also give lengths in mm.\n\n"
    "Examples:\n\n"
    "\b\n"
    "  thermodem predict --packing dense --pT 100 --dT 10\n"
    "  thermodem run experiments/quickstart.yaml\n"
    "  thermodem table results/quickstart\n"
    "  thermodem run -h",
    cls=_Group,
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
    rich_markup_mode=None,  # help texts say [kPa], [K]: not markup
    context_settings={"help_option_names": ["-h", "--help"]},
)

EXIT_PROBLEM = 2  # invalid input / invalid card


def _floats(text: str | None, option: str) -> list[float] | None:
    """'10,100,1000' -> [10.0, 100.0, 1000.0] (order kept, duplicates dropped).

    Python's float() also reads '1_000' as 1000: an underscore is refused (it is a typo as often
    as a digit separator)."""
    if text is None:
        return None
    out: list[float] = []
    for item in text.split(","):
        item = item.strip()
        try:
            if "_" in item:
                raise ValueError(item)
            v = float(item)
        except ValueError:
            raise typer.BadParameter(f"{item!r} is not a number", param_hint=option) from None
        if v not in out:
            out.append(v)
    if not out:
        raise typer.BadParameter("give at least one value", param_hint=option)
    return out


def _fail(message: str) -> None:
    typer.echo(f"error: {message}", err=True)
    raise typer.Exit(EXIT_PROBLEM)


def _version(value: bool) -> None:
    if value:
        from thermodem import __version__

        typer.echo(f"thermodem {__version__}")
        raise typer.Exit()


@app.callback()
def _main(
    version: Annotated[
        bool, typer.Option("--version", callback=_version, is_eager=True, help="Print the version.")
    ] = False,
) -> None:
    """Thermally induced stress in granular materials (analytical eq. 14 and DEM)."""


# Options shared by the commands that run tasks (run, tradeoff)
WorkersOption = Annotated[
    int | None,
    typer.Option(
        "--workers",
        metavar="N",
        min=1,
        help="Local worker processes, >= 1. [default: the number of cores]",
    ),
]
SchedulerOption = Annotated[
    str | None,
    typer.Option(
        "--scheduler",
        metavar="ADDRESS",
        help="Run the tasks on a Dask distributed cluster, e.g. tcp://host:8786 "
        "(pip install 'thermodem[cluster]').",
    ),
]


@app.command()
def predict(
    pT: Annotated[
        str | None,
        typer.Option(
            "--pT",
            metavar="KPA",
            help="Initial isotropic stress p_T [kPa]; one value or a comma list. "
            "[default: 10,100,1000]",
        ),
    ] = None,
    dT: Annotated[
        str | None,
        typer.Option(
            "--dT",
            metavar="K",
            help="Temperature change dT [K] (negative = cooling); comma list. [default: 1,10,50]",
        ),
    ] = None,
    packing: Annotated[
        str | None,
        typer.Option(
            "--packing",
            metavar="NAME",
            help="fcc | sc (exact lattices) | dense | medium | loose (Table 4 e_T, Z_T at the "
            "nearest p_T); comma list. [default: all five side by side]",
        ),
    ] = None,
    e: Annotated[
        float | None,
        typer.Option("--e", metavar="E", help="Explicit void ratio e_T [-] (with --Z)."),
    ] = None,
    Z: Annotated[
        float | None,
        typer.Option(
            "--Z", metavar="Z", help="Explicit mean coordination number Z_T [-] (with --e)."
        ),
    ] = None,
    material: Annotated[
        str | None,
        typer.Option(
            "--material",
            metavar="NAME",
            help="Named material, e.g. glass (Table 1), quartz, steel; 'list' prints them all with "
            "their values and sources. [default: glass; with --from: the snapshot's own material "
            "if it has one]",
        ),
    ] = None,
    G: Annotated[
        float | None,
        typer.Option("--G", metavar="GPA", help="Shear modulus G [GPa] (overrides --material)."),
    ] = None,
    nu: Annotated[
        float | None,
        typer.Option("--nu", metavar="NU", help="Poisson's ratio nu [-] (overrides --material)."),
    ] = None,
    alpha: Annotated[
        float | None,
        typer.Option(
            "--alpha",
            metavar="PER_K",
            help="Linear thermal expansion alpha [1/K] (overrides --material).",
        ),
    ] = None,
    target: Annotated[
        str | None,
        typer.Option(
            "--target",
            metavar="KPA",
            help="Inverse: target stress [kPa] (comma list); prints the dT [K] that reaches it.",
        ),
    ] = None,
    delta: Annotated[
        bool, typer.Option("--delta", help="Show dp = p_{T+dT} - p_T [kPa] instead of p_{T+dT}.")
    ] = False,
    digits: Annotated[
        int | None,
        typer.Option(
            "--digits",
            metavar="N",
            min=0,
            max=12,
            help="Decimals printed (table only), 0 to 12. [default: 1; 3 with --from]",
        ),
    ] = None,
    as_json: Annotated[
        bool, typer.Option("--json", help="Print machine-readable JSON (full precision).")
    ] = False,
    sizes: Annotated[
        str | None,
        typer.Option(
            "--sizes",
            metavar="SPEC",
            help="Size distribution, radii in mm: uniform:RMIN,RMAX | lognormal:MEDIAN,SIGMA | "
            "discrete:R1=F1,R2=F2,... | grading:D1=P1,... (sieve size mm = percent passing), "
            "optionally ending @number, @volume or @mass. Prints dp [kPa] of eq. (14) beside "
            "the generalised prediction (docs/theory.md).",
        ),
    ] = None,
    grading: Annotated[
        Path | None,
        typer.Option(
            "--grading",
            metavar="FILE.csv",
            help="Grading curve as CSV: per line 'sieve size [mm], percent passing by mass [%]' "
            "(from 0 % to 100 %, log-linear between sieves); as --sizes.",
            show_default=False,
        ),
    ] = None,
    card: Annotated[
        Path | None,
        typer.Option(
            "--card",
            metavar="CARD.yaml",
            help="Take the material from an experiment card, its temperature_dependence table "
            "included (eq. 14 generalised, docs/theory.md); not with --material, --G, --nu, "
            "--alpha.",
            show_default=False,
        ),
    ] = None,
    from_path: Annotated[
        Path | None,
        typer.Option(
            "--from",
            metavar="FILE",
            help="Error budget of eq. (14) for this packing: a thermodem H5MD snapshot (.h5) or "
            "a LAMMPS data file (atom_style sphere, SI units). Its own p_T, e and Z are used; "
            "prints eq. (14) and three corrections up to the exact Fix stress.",
            show_default=False,
        ),
    ] = None,
) -> None:
    """Predict the stress p_{T+dT} [kPa] after heating by dT [K].

    Eq. (14) of the paper, with the particle centres fixed. Stresses in kPa, temperatures in K, G in GPa, alpha in 1/K. The packing's e_T and Z_T are
    exact (fcc, sc), from Table 4 (dense, medium, loose) or given (--e, --Z); the material is
    Table 1's glass unless --material, --G, --nu or --alpha say otherwise. Computes in an
    instant, runs no simulation.

    With --from PACKING: the error budget of eq. (14) for that packing, in four steps (eq. 14;
    each contact's own overlap; plus the contacts the growth closes; plus the exact branch
    lengths = the DEM Fix stress). No dynamics is run.

    Examples:

    \b
      thermodem predict --packing fcc --pT 10,100,1000 --dT 0,1,10,50   # Table 2
      thermodem predict --packing dense --pT 100 --dT 10 --material quartz
      thermodem predict --packing loose --pT 100 --target 200           # dT for 200 kPa
      thermodem predict --material list
      thermodem predict --from examples/fcc3_100kPa.data --dT 10
      thermodem predict --packing medium --pT 100 --dT 10 --sizes uniform:0.25,0.75
      thermodem predict --packing fcc --pT 100 --dT 10,50 --card examples/temperature_dependent.yaml
    """
    from thermodem import predict as pr

    try:
        if material is not None and material.strip().lower() == "list":
            out = pr.material_list(as_json)
        elif from_path is not None:
            given = {"--pT": pT, "--packing": packing, "--e": e, "--Z": Z, "--target": target}
            given |= {"--sizes": sizes, "--grading": grading, "--card": card}
            pr.from_clash(given, delta)
            dTs = _floats(dT, "--dT")
            out = pr.from_packing(
                from_path, dTs, material, G, nu, alpha, digits=digits, as_json=as_json
            )
        elif sizes is not None or grading is not None:
            from thermodem import predict_sizes as ps

            if target is not None or delta:
                _fail("--sizes/--grading print dp [kPa] forward: drop --target and --delta")
            if card is not None:
                _fail("--card (a temperature-dependent material) does not combine with "
                      "--sizes/--grading yet: give --material, --G, --nu, --alpha")  # fmt: skip
            p_T = _floats(pT, "--pT") or pr.DEFAULT_P_T_KPA
            names = [n for n in packing.split(",") if n.strip()] if packing else None
            out = ps.command(
                ps.load(sizes, grading), p_T, _floats(dT, "--dT"),
                pr.material(material, G, nu, alpha), pr.packings(names, e, Z),
                digits=digits, as_json=as_json,
            )  # fmt: skip
        else:
            p_T = _floats(pT, "--pT") or pr.DEFAULT_P_T_KPA
            targets = _floats(target, "--target")
            pr.one_direction(dT, targets)
            names = [n for n in packing.split(",") if n.strip()] if packing else None
            out = pr.command(
                p_T, _floats(dT, "--dT"), targets, names, e, Z, material, G, nu, alpha,
                delta=delta, digits=digits, as_json=as_json, card=card,
            )  # fmt: skip
    except ValueError as exc:  # TheoryInputError, SnapshotError: the message names the input
        _fail(str(exc))
    _print_output(out)


def _print_output(out) -> None:
    """JSON text goes to stdout verbatim (its warnings to stderr); a rich renderable is printed by
    a plain console."""
    if isinstance(out.body, str):
        sys.stdout.write(out.body)
    else:
        from rich.console import Console

        Console().print(out.body)
    for w in out.warnings:
        typer.echo(f"warning: {w}", err=True)


@app.command()
def validate(
    cards: Annotated[
        list[Path],
        typer.Argument(
            metavar="CARD", help="Experiment card(s) (YAML) to check.", show_default=False
        ),
    ],
) -> None:
    """Check experiment cards; print every problem; exit 2 on any.

    Each problem is printed as file:line: yaml.path: reason; a valid card gets one line (its
    samples, p_T, dT and modes) and any warning about its compression rate. Writes nothing.

    Examples:

    \b
      thermodem validate experiments/quickstart.yaml
      thermodem validate experiments/*.yaml
    """
    from thermodem.card import file_problems

    n_bad = 0
    for path in cards:
        card, problems = file_problems(path)
        if problems:
            n_bad += 1
            for p in problems:
                typer.echo(str(p))
        elif card is not None:
            typer.echo(f"{path}: ok ({_card_outline(card)})")
            _warn_inertial([(card, str(path))], err=False)
    if n_bad:
        typer.echo(f"{n_bad} of {len(cards)} card(s) invalid", err=True)
        raise typer.Exit(EXIT_PROBLEM)


def _card_outline(card) -> str:
    """'2 sample(s), 1 p_T, 3 dT, modes fix/release, 1 path (40 segments)' of a valid card."""
    parts = [f"{len(card.samples)} sample(s)", f"{len(card.compression.p_T_kPa)} p_T"]
    if card.heating is not None:
        parts.append(f"{len(card.heating.dT_K)} dT, modes {'/'.join(card.heating.modes)}")
    if card.paths:
        n = sum(len(p.temperatures()) for p in card.paths)
        parts.append(f"{len(card.paths)} path(s) ({n} segments)")
    return ", ".join(parts)


@app.command()
def schema(
    out: Annotated[
        Path | None,
        typer.Option(
            "--out",
            metavar="FILE",
            help="Where to write the JSON schema. [default: schemas/experiment.schema.json in "
            "the current directory; with --docs: docs/cards.md]",
            show_default=False,
        ),
    ] = None,
    check: Annotated[
        bool,
        typer.Option(
            "--check",
            help="Write nothing; exit 1 if the file is missing or differs from what would be "
            "written (stale).",
        ),
    ] = False,
    docs: Annotated[
        bool,
        typer.Option(
            "--docs",
            help="Write docs/cards.md instead: every card field, its unit, default and meaning, "
            "generated from the models.",
        ),
    ] = False,
) -> None:
    """Write the cards' JSON schema, or with --docs docs/cards.md.

    The schema lets editors check cards as you type (yaml-language-server: the shipped cards
    name it on their first line); docs/cards.md lists every card field with its unit, default
    and meaning. Both are generated from the card models. Paths are relative to the current
    directory: run it from the repository root.

    Examples:

    \b
      thermodem schema
      thermodem schema --docs
      thermodem schema --check && thermodem schema --docs --check
    """
    from thermodem.card import schema_json
    from thermodem.card.docs import DOCS_PATH, cards_markdown, write_or_check

    if docs:
        path, text = out or DOCS_PATH, cards_markdown()
    else:
        path, text = out or Path("schemas/experiment.schema.json"), schema_json()
    code, message = write_or_check(path, text, check)
    typer.echo(message, err=bool(code))
    if code:
        raise typer.Exit(code)


def _console():
    """A rich console; when output is not a terminal, wide enough for the tables (no wrapping)."""
    from rich.console import Console

    console = Console(highlight=False)
    if not console.is_terminal:
        console.width = max(console.width, 150)
    return console


def _warn_inertial(loaded, err: bool = True) -> None:
    """Print a warning for each loaded compression phase beyond the quasi-static range."""
    from thermodem.protocol.compress import inertial_warnings

    for card, _ in loaded:
        for w in inertial_warnings(card):
            typer.echo(f"warning: {card.name}: {w}", err=err)


def _load_cards(cards: list[Path]):
    """Validate every card first; on any problem print them all (file:line: path: reason), exit 2."""
    from thermodem.card import CardProblem, file_problems

    loaded = []
    problems: list[CardProblem] = []
    for path in cards:
        card, found = file_problems(path)
        problems += found
        if card is not None and not found:
            loaded.append((card, str(path)))
    if problems:
        for p in problems:
            typer.echo(str(p), err=True)
        n_bad = len({p.file for p in problems})
        typer.echo(f"{n_bad} of {len(cards)} card(s) invalid; nothing was run or written", err=True)
        raise typer.Exit(EXIT_PROBLEM)
    return loaded


@app.command()
def run(
    cards: Annotated[
        list[Path],
        typer.Argument(
            metavar="CARD", help="Experiment card(s) (YAML) to run.", show_default=False
        ),
    ],
    out: Annotated[
        Path | None,
        typer.Option(
            "--out",
            metavar="DIR",
            help="Results root: each card goes to DIR/<card name>, or DIR/<output.directory> "
            "when the card sets one. [default: the current directory's results/, i.e. "
            "results/<card name>, or <output.directory> itself when the card sets one]",
            show_default=False,
        ),
    ] = None,
    workers: WorkersOption = None,
    scheduler: SchedulerOption = None,
    heartbeat: Annotated[
        float | None,
        typer.Option(
            "--heartbeat",
            metavar="S",
            help="Seconds between the plain progress lines printed when the output is not a "
            "terminal (a log file); 0: none. [default: $THERMODEM_HEARTBEAT_S, else 10]",
            show_default=False,
        ),
    ] = None,
) -> None:
    """Run experiment cards: compression, heating, summaries.

    Compression to each p_T of the card, then heating by each dT in the card's modes (Fix:
    particle centres fixed; Release: the packing relaxes).

    Every card is validated first (any problem: exit 2, nothing written). Each card's results
    folder gets summary.json / summary.csv (eq. 14 beside the DEM), index.csv, a record per
    task and, as output.snapshots says, its snapshot; the run ends with the card's slice of the
    paper's tables. Finished tasks are never recomputed: a rerun resumes where the last one
    stopped (thermodem ls shows where). Exit 1 if a task failed.

    Examples:

    \b
      thermodem run experiments/quickstart.yaml
      thermodem run experiments/random_fix.yaml experiments/random_release.yaml --workers 2
      thermodem run card.yaml --out /scratch/thermodem    # -> /scratch/thermodem/<card name>
    """
    loaded = _load_cards(cards)
    _warn_inertial(loaded)
    from thermodem import report
    from thermodem.runner import RunnerError
    from thermodem.runner import run as run_cards

    console = _console()
    try:
        display = report.RunDisplay(console, heartbeat_s=heartbeat)
    except ValueError as exc:  # $THERMODEM_HEARTBEAT_S is not a number
        _fail(str(exc))
    try:
        with display:
            outcome = run_cards(
                loaded, out=out, workers=workers, scheduler=scheduler, event=display.event
            )
    except RunnerError as exc:
        _fail(str(exc))
    except KeyboardInterrupt:
        typer.echo("interrupted: finished tasks are kept; run again to resume", err=True)
        raise typer.Exit(130) from None
    for card, _src in loaded:
        console.print(report.run_summary(card, outcome.rows.get(card.name, [])))
        console.print(f"results: {outcome.folders[card.name]}")
    console.print(
        f"{len(outcome.executed)} task(s) computed, {len(outcome.cached)} already done, "
        f"{len(outcome.copied)} copied, {len(outcome.failed)} failed, "
        f"{len(outcome.skipped)} skipped, in {outcome.wall_s:.1f} s"
    )
    if outcome.failed:
        for key, msg in outcome.failed.items():
            typer.echo(f"failed: {outcome.labels.get(key, key)}: {msg}", err=True)
        raise typer.Exit(1)


def _table_inputs(results: list[Path] | None, out: Path | None):
    from thermodem import report

    folders = report.results_folders(results)
    if results and not folders:
        _fail(f"no results (summary.json) in {', '.join(str(p) for p in results)}")
    if out is None:
        out = folders[0] if len(folders) == 1 else Path(results[0] if results else "results")
        if out.is_file():
            out = out.parent
    return folders, report.load_rows(folders), out


ResultsArg = Annotated[
    list[Path] | None,
    typer.Argument(
        metavar="FOLDER",
        help="Results folders (with summary.json), or roots holding them. [default: every "
        "results folder under results/ in the current directory]",
        show_default=False,
    ),
]


@app.command()
def table(
    results: ResultsArg = None,
    out: Annotated[
        Path | None,
        typer.Option(
            "--out",
            metavar="DIR",
            help="Where tables.md and the CSVs go. [default: the results folder when there is "
            "one; else the first FOLDER given, or results/]",
            show_default=False,
        ),
    ] = None,
    fig: Annotated[
        bool,
        typer.Option(
            "--figure",
            help="Also write Fig. 1 (fig1.png, fig1.pdf) and, for temperature paths, cycles.png "
            "and cycles.pdf.",
        ),
    ] = False,
    pT: Annotated[
        float | None,
        typer.Option("--pT", metavar="KPA", help="Only this p_T [kPa] in Fig. 1. [default: all]"),
    ] = None,
) -> None:
    """Print the paper's Tables 2-6 from results; write tables.md.

    Each cell reads ours | paper (— = not computed yet); several realisations of one cell (other
    seeds) show their mean and standard deviation. Then every result without a paper cell, and
    the temperature paths (the value after each full cycle; tables.md also every segment). A
    result meets a paper cell only where its experiment is the paper's (one line says why not).
    Writes tables.md and one CSV per table (cycles_segments.csv, cycles_after.csv for paths).

    Examples:

    \b
      thermodem table                       # every folder under results/
      thermodem table results/quickstart
      thermodem table results/random_fix results/random_release --figure --out paper/
    """
    from thermodem import report

    folders, rows, out = _table_inputs(results, out)
    tables = report.build_tables(rows)
    console = _console()
    console.print(report.rich_tables(tables, rows))
    written = report.write_tables(tables, rows, out)
    src = ", ".join(str(f) for f in folders) or "no results yet"
    console.print(f"from {src}", markup=False)
    if fig:
        try:
            paths = report.every_figure(rows, out, pT)
        except report.NothingToDraw as exc:
            console.print("wrote " + ", ".join(str(p) for p in written), markup=False)
            _fail(f"{exc} (in {src})")
        written += paths
    console.print("wrote " + ", ".join(str(p) for p in written), markup=False)


@app.command()
def plot(
    results: ResultsArg = None,
    out: Annotated[
        Path | None,
        typer.Option(
            "--out",
            metavar="DIR",
            help="Where fig1.png / fig1.pdf go. [default: as for 'table']",
            show_default=False,
        ),
    ] = None,
    pT: Annotated[
        float | None,
        typer.Option("--pT", metavar="KPA", help="Only this p_T [kPa]. [default: every p_T]"),
    ] = None,
) -> None:
    """Write Figure 1 (fig1.png, fig1.pdf) and the temperature paths' figure (cycles.png, .pdf).

    Fig. 1: the difference in dp between eq. (14) and DEM [%] and p_{T+dT} [kPa] against dT
    [K], per sample, mode and p_T, the spread over realisations as error bars, beside the
    paper's values where the experiment is the paper's. cycles: p (fixed cell) or eps_v
    (constant stress) against T along each path, and its value after each full cycle (mean
    +- sd over realisations). Exit 2 when there is nothing to draw.

    Examples:

    \b
      thermodem plot results/random_fix results/random_release
      thermodem plot --pT 1000 --out figures/
    """
    from thermodem import report

    folders, rows, out = _table_inputs(results, out)
    try:
        paths = report.every_figure(rows, out, pT)
    except report.NothingToDraw as exc:
        src = ", ".join(str(f) for f in folders) or "no results yet"
        _fail(f"{exc} (in {src})")
    typer.echo("wrote " + ", ".join(str(p) for p in paths))


@app.command()
def history(
    snapshot: Annotated[
        Path,
        typer.Argument(
            metavar="SNAPSHOT", help="A stage's H5MD snapshot (tasks/KEY.h5 of a results folder)."
        ),
    ],
    out: Annotated[
        Path | None,
        typer.Option(
            "--out",
            metavar="NAME",
            help="Where NAME.png / NAME.pdf go. [default: beside the snapshot, "
            "<snapshot name>.history]",
            show_default=False,
        ),
    ] = None,
) -> None:
    """Draw a compression or release stage's history (PNG and PDF).

    p [kPa] (log) with its target, e, Z, the servo strain rate, the unbalanced-force ratio and
    the kinetic energy (log) against step and time; see docs/history.md. Exit 2 when the
    snapshot holds no history (older snapshots, Fix and lattice stages).

    Examples:

    \b
      thermodem ls results/quickstart --status done      # the tasks and their files
      thermodem history results/quickstart/tasks/KEY.h5
      thermodem history SNAPSHOT.h5 --out figures/approach
    """
    from thermodem.report.history import NoHistory, history_figure
    from thermodem.snapshot import SnapshotError

    if not snapshot.is_file():
        _fail(f"{snapshot}: no such file")
    try:
        paths = history_figure(snapshot, out)
    except (NoHistory, SnapshotError) as exc:
        _fail(str(exc))
    typer.echo("wrote " + ", ".join(str(p) for p in paths))


@app.command(rich_help_panel=DEVELOPERS)
def bench(
    steps: Annotated[
        int, typer.Option("--steps", metavar="N", help="Time steps timed per run.")
    ] = 10000,
    threads: Annotated[
        str | None,
        typer.Option(
            "--threads",
            metavar="N[,N...]",
            help="Comma list of thread counts. [default: 1 and every thread numba has]",
        ),
    ] = None,
    lammps: Annotated[
        bool, typer.Option("--lammps", help="Also time LAMMPS (Debian 'lammps') on the same state.")
    ] = False,
    export: Annotated[
        Path | None,
        typer.Option(
            "--export-lammps",
            metavar="DIR",
            help="Write the state as a LAMMPS data file + input here.",
        ),
    ] = None,
    jit: Annotated[
        bool, typer.Option("--jit/--no-jit", help="Measure Numba JIT cold/warm.")
    ] = True,
    repeats: Annotated[
        int,
        typer.Option(
            "--repeats", metavar="N", min=1, help="Interleaved rounds (medians are quoted), >= 1."
        ),
    ] = 5,
    state: Annotated[
        Path | None,
        typer.Option(
            "--state",
            metavar="SNAPSHOT",
            help="Time this H5MD snapshot instead of the standard state (figures go to "
            "results/bench/bench-SNAPSHOT.json, SNAPSHOT the file's name without .h5).",
        ),
    ] = None,
) -> None:
    """Time the DEM engine (and LAMMPS) on a standard state.

    A tool for developers of the method, not for its users. The standard dense state: 5093 spheres at 1000 kPa, mu = 0.35, fixed cell. Reports
    particle-steps/s on 1 and 2 threads, rebuilds, pairs, JIT time, and the host's ceiling for
    the 2-thread speed-up (every thread running the whole pair pass on private copies, nothing
    shared); with --lammps LAMMPS on the same state, every configuration once per round so the
    ratios are side by side. Prints figures and writes results/bench/bench.json (in the current
    directory); it is not a test. The state is prepared once and cached in results/bench/.
    Takes minutes and all the cores.

    Examples:

    \b
      thermodem bench --steps 2000 --repeats 3
      thermodem bench --threads 1,2 --lammps
      thermodem bench --threads 1 --lammps --state results/poly_uniform/tasks/KEY.h5
    """
    import json

    from thermodem import bench as b
    from thermodem._atomic import atomic_write_bytes

    t = [int(v) for v in _floats(threads, "--threads")] if threads else None
    try:
        res = b.main(
            steps=steps, threads=t, lammps=lammps, lammps_dir=export, jit=jit, repeats=repeats,
            log=typer.echo, state_path=state,
        )  # fmt: skip
    except ValueError as exc:  # SnapshotError of --state: the message names the file and field
        _fail(str(exc))
    name = "bench.json" if state is None else f"bench-{state.stem}.json"
    path = b.STANDARD.parent / name
    atomic_write_bytes(path, (json.dumps(res, indent=1, default=float) + "\n").encode())
    typer.echo(f"figures written to {path}")


@app.command(rich_help_panel=DEVELOPERS)
def tradeoff(
    card: Annotated[
        Path,
        typer.Argument(metavar="CARD", help="Card with a random sample.", show_default=False),
    ],
    sample: Annotated[
        str | None,
        typer.Option(
            "--sample", metavar="NAME", help="Sample name. [default: the card's first random one]"
        ),
    ] = None,
    n: Annotated[
        int | None,
        typer.Option(
            "--n",
            metavar="N",
            help="Number of spheres of the sample at every rung of the ladder.",
        ),
    ] = 1000,
    k: Annotated[
        int,
        typer.Option(
            "--k",
            metavar="K",
            min=2,
            help="Realisations per rung, >= 2: RSA seeds seed, seed+1, ..., seed+K-1 of the "
            "sample, the same seeds at every rung.",
        ),
    ] = 8,
    pT: Annotated[
        float, typer.Option("--pT", metavar="KPA", help="p_T of the comparison [kPa].")
    ] = 100.0,
    dT: Annotated[
        float, typer.Option("--dT", metavar="K", help="Temperature increment [K].")
    ] = 10.0,
    out: Annotated[
        Path,
        typer.Option(
            "--out",
            metavar="DIR",
            help="Output folder (relative: to the current one); the runs are cached in DIR/runs/.",
        ),
    ] = Path("results/tradeoff"),
    sizes: Annotated[
        str | None,
        typer.Option(
            "--sizes",
            metavar="N[,N...]",
            help="Comma list of N (e.g. 500,1000,2000,5093): run the sample-size ladder "
            "(the card's numerics at each N, against the largest) instead of the numerics "
            "ladder; --n is then not used.",
        ),
    ] = None,
    timestep_factors: Annotated[
        str | None,
        typer.Option(
            "--timestep-factors",
            metavar="F[,F...]",
            help="Comma list of time-step factors (e.g. 0.05,0.1,0.2): a ladder of only these "
            "at the card's other numerics, against the smallest (tradeoff_timestep.*).",
        ),
    ] = None,
    target_error: Annotated[
        float | None,
        typer.Option(
            "--target-error",
            metavar="X",
            help="Name the fastest rung whose bias interval lies inside +-X for every quantity "
            "(X in % of the reference mean; percentage points for the eq. 14 differences) and "
            "print the card fragment that selects it (with --sizes: the fastest N).",
        ),
    ] = None,
    workers: WorkersOption = None,
    scheduler: SchedulerOption = None,
) -> None:
    """Measure the speed/accuracy trade of the numerics, over realisations.

    A tool for developers of the method, not for its users. Prepares and heats one random sample
    (K realisations: RSA seeds) at a ladder of numerics (density scaling, time-step factor,
    strain rate, tolerances) through the runner (cached in DIR/runs/: a rerun computes only
    what is new) and reports, per rung, the wall time per realisation and the bias of e_T,
    Z_T, Fix and Release dp and of the eq. (14) differences against the highest-fidelity
    setting, with 95 % intervals (paired by seed) and the realisations' scatter: tradeoff.md,
    tradeoff.json (every realisation's values), tradeoff.png (Pareto plot). Stresses in kPa,
    dT in K. Takes tens of minutes (docs/tradeoff.md).

    Examples:

    \b
      thermodem tradeoff experiments/random_fix.yaml --n 500 --k 5
      thermodem tradeoff experiments/random_release.yaml --sample medium --target-error 0.5
      thermodem tradeoff experiments/random_release.yaml --sample medium --n 5093 \\
          --timestep-factors 0.05,0.1,0.2
      thermodem tradeoff experiments/random_fix.yaml --sizes 500,1000,2000 --pT 100 --dT 10
    """
    from thermodem import report
    from thermodem.runner import RunnerError
    from thermodem.tradeoff import TradeoffError, main, sizes_only

    if sizes and timestep_factors:
        _fail("give --sizes or --timestep-factors, not both")
    if target_error is not None and not target_error > 0:
        _fail(f"--target-error {target_error:g} must be > 0 (percent)")
    factors = _floats(timestep_factors, "--timestep-factors")
    if factors is not None and (len(factors) < 2 or not all(0 < f <= 1 for f in factors)):
        _fail("--timestep-factors: give at least two factors, each in (0, 1]")
    n_list = [int(v) for v in _floats(sizes, "--sizes")] if sizes else None
    if n_list is not None and (len(n_list) < 2 or min(n_list) < 2):
        _fail("--sizes: give at least two sizes, each >= 2")
    _load_cards([card])  # every problem of the card, exit 2
    display = report.RunDisplay(_console())
    lines: list[str] = []  # printed once the live display is gone
    runs = {"k": k, "workers": workers, "scheduler": scheduler, "event": display.event}
    try:
        with display:
            if n_list:
                sizes_only(card, sample, n_list, pT, dT, out, target_error=target_error,
                           log=lines.append, **runs)  # fmt: skip
            else:
                main(card, sample, n, pT, dT, out, timestep_factors=factors,
                     target_error=target_error, log=lines.append, **runs)  # fmt: skip
    except (ValueError, RunnerError) as exc:  # a sample not in the card, a folder not usable
        _fail(str(exc))
    except TradeoffError as exc:
        typer.echo(f"error: {exc}", err=True)
        raise typer.Exit(1) from None
    except KeyboardInterrupt:
        typer.echo("interrupted: finished tasks are kept in --out's runs/; run again to resume",
                   err=True)  # fmt: skip
        raise typer.Exit(130) from None
    typer.echo("\n".join(lines))


@app.command("ls")
def ls(
    results: Annotated[
        list[Path] | None,
        typer.Argument(
            metavar="FOLDER",
            help="Results folders, or folders holding them. [default: results/ in the current "
            "directory]",
            show_default=False,
        ),
    ] = None,
    status: Annotated[
        str | None,
        typer.Option(
            "--status",
            metavar="STATUS[,STATUS...]",
            help="Only tasks of these statuses, a comma list of done, running, partial, failed, "
            "skipped, missing.",
        ),
    ] = None,
) -> None:
    """List every task of results folders with its status and file.

    For each task: sample, stage, p_T [kPa], dT [K], mode, status (done / running / partial:
    interrupted, resumable / failed / skipped: its parent failed / missing), wall time [s] and
    its file (tasks/KEY.h5 or .json). Reads only: the status comes from the files themselves
    (index.csv adds failed / skipped / running). See docs/results.md.

    Examples:

    \b
      thermodem ls
      thermodem ls results/quickstart --status failed,skipped
    """
    from thermodem.runner.index import (
        STATUSES,
        ListingError,
        format_listing,
        listing,
        results_folders,
    )

    wanted = None
    if status is not None:
        wanted = {s.strip() for s in status.split(",") if s.strip()}
        bad = sorted(wanted - set(STATUSES))
        if bad or not wanted:
            _fail(f"--status {status!r}: one or more of {', '.join(STATUSES)}")
    paths = results or [Path("results")]
    folders = results_folders(paths)
    if not folders:
        _fail(f"no results folder (provenance.json) in {', '.join(str(p) for p in paths)}")
    out = []
    for folder in folders:
        try:
            out.append(format_listing(listing(folder), wanted))
        except ListingError as exc:
            _fail(str(exc))
    typer.echo("\n\n".join(out))


def _snapshot_arg(path: Path) -> None:
    if not path.exists():
        _fail(f"{path}: no such file")
    if not path.is_file():
        _fail(f"{path}: not a file")


@app.command()
def export(
    snapshot: Annotated[
        Path, typer.Argument(metavar="SNAPSHOT", help="A thermodem H5MD snapshot (.h5).")
    ],
    fmt: Annotated[
        str,
        typer.Option(
            "--format",
            metavar="FORMAT",
            help="extxyz (OVITO, ASE) | lammps-data (read_data) | lammps-dump (atoms + contacts "
            "as dump local: read_dump, OVITO bonds) | xdmf (ParaView, meshio: particles + "
            "contacts as lines).",
            show_default=False,
        ),
    ],
    out: Annotated[
        Path | None,
        typer.Option(
            "--out",
            metavar="PATH",
            help="Output file, or an existing folder for the default name. [default: beside "
            "the snapshot, its name with .extxyz / .data / .dump / .xdmf] Companion files "
            "(NAME.contacts.dump, NAME.contacts.xdmf, NAME.xdmf.h5) go beside it.",
            show_default=False,
        ),
    ] = None,
    scaled_density: Annotated[
        bool,
        typer.Option(
            "--scaled-density",
            help="lammps-data only: write the density as scaled for the time step (s * rho), "
            "so LAMMPS's masses equal the simulation's, instead of the physical one.",
        ),
    ] = False,
) -> None:
    """Export a snapshot for OVITO, ParaView, ASE or LAMMPS.

    Writes positions, radii, velocities, per-particle Z, rattler flag and stress [Pa,
    compression positive], the periodic box, and (lammps-dump, xdmf) the contacts with their
    normal force [N]. Snapshots are the tasks/KEY.h5 files of a results folder (thermodem ls
    lists them). See docs/viewing.md.

    Examples:

    \b
      thermodem export results/quickstart/tasks/KEY.h5 --format extxyz
      thermodem export SNAPSHOT.h5 --format xdmf --out views/
      thermodem export SNAPSHOT.h5 --format lammps-data --scaled-density
    """
    from thermodem.snapshot.export import export as export_snapshot

    _snapshot_arg(snapshot)
    try:
        paths = export_snapshot(snapshot, fmt, out, scaled_density=scaled_density or None)
    except (ValueError, OSError) as exc:  # SnapshotError, ExportError: one line naming the cause
        _fail(str(exc))
    typer.echo("wrote " + ", ".join(str(p) for p in paths))


@app.command()
def chains(
    snapshot: Annotated[
        Path, typer.Argument(metavar="SNAPSHOT", help="A thermodem H5MD snapshot (.h5).")
    ],
    out: Annotated[
        Path | None,
        typer.Option(
            "--out",
            metavar="NAME",
            help="Output name without suffix: writes NAME.png and NAME.pdf. [default: "
            "force_chains_<snapshot name> beside the snapshot]",
            show_default=False,
        ),
    ] = None,
    axis: Annotated[
        str,
        typer.Option("--axis", metavar="AXIS", help="Normal of the slab's mid-plane: x, y or z."),
    ] = "z",
    half_width: Annotated[
        float | None,
        typer.Option(
            "--half-width",
            metavar="MM",
            help="Half thickness of the slab [mm]. [default: one mean particle diameter]",
            show_default=False,
        ),
    ] = None,
) -> None:
    """Draw the force chains of a snapshot (PNG and PDF).

    The particles whose centre lies within the slab around the mid-plane (axis = L/2) and
    their contacts as lines whose width follows the normal force; periodic contacts are cut at
    the box faces.

    Examples:

    \b
      thermodem chains results/bench/standard_state.h5
      thermodem chains SNAPSHOT.h5 --axis x --half-width 1.0 --out figures/chains
    """
    from thermodem.report.chains import AXES, chains_figure

    _snapshot_arg(snapshot)
    if axis not in AXES:
        _fail(f"--axis {axis!r}: one of x, y, z")
    if half_width is not None and not half_width > 0:
        _fail(f"--half-width {half_width}: must be a positive number of mm")
    if out is None:
        out = snapshot.with_name(f"force_chains_{snapshot.stem}")
    if not out.parent.is_dir():
        _fail(f"cannot write {out}.png: folder {out.parent} does not exist")
    hw = None if half_width is None else half_width * 1e-3
    try:
        paths, info = chains_figure(snapshot, out, axis, hw)
    except (ValueError, OSError) as exc:
        _fail(str(exc))
    typer.echo(
        f"{info['particles']} particles and {info['contacts']} contacts in the slab "
        f"({info['crossing']} across a periodic face); wrote " + ", ".join(str(p) for p in paths)
    )


def main() -> None:  # pragma: no cover - console entry point alternative
    app()


if __name__ == "__main__":  # pragma: no cover
    app()
