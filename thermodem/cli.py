"""The ``thermodem`` command line: thin typer commands; the work lives in the modules they import.

Heavy modules are imported inside the command functions, so ``thermodem predict`` loads neither
numba nor h5py (tests/test_cli_predict.py checks ``sys.modules``). Add new commands the same way:
parse options, import inside the function, call, print.
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Annotated

import typer

app = typer.Typer(
    name="thermodem",
    help="Thermally induced stress in granular materials: eq. (14) of Morimoto et al. and DEM checks.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
    rich_markup_mode=None,  # help texts say [kPa], [K]: not markup
)

EXIT_PROBLEM = 2  # invalid input / invalid card


def _floats(text: str | None, option: str) -> list[float] | None:
    """'10,100,1000' -> [10.0, 100.0, 1000.0] (order kept, duplicates dropped)."""
    if text is None:
        return None
    out: list[float] = []
    for item in text.split(","):
        item = item.strip()
        try:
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


@app.command()
def predict(
    pT: Annotated[
        str,
        typer.Option("--pT", help="Initial isotropic stress p_T [kPa]; one value or a comma list."),
    ] = "10,100,1000",
    dT: Annotated[
        str | None,
        typer.Option(
            "--dT",
            help="Temperature change dT [K] (negative = cooling); comma list. [default: 1,10,50]",
        ),
    ] = None,
    packing: Annotated[
        str | None,
        typer.Option(
            "--packing",
            help="fcc | sc (exact lattices) | dense | medium | loose (Table 4 e_T, Z_T at the nearest p_T); "
            "comma list. Default: all five side by side.",
        ),
    ] = None,
    e: Annotated[
        float | None, typer.Option("--e", help="Explicit void ratio e_T [-] (with --Z).")
    ] = None,
    Z: Annotated[
        float | None,
        typer.Option("--Z", help="Explicit mean coordination number Z_T [-] (with --e)."),
    ] = None,
    material: Annotated[
        str, typer.Option("--material", help="Named material: glass (Table 1).")
    ] = "glass",
    G: Annotated[
        float | None, typer.Option("--G", help="Shear modulus G [GPa] (overrides --material).")
    ] = None,
    nu: Annotated[
        float | None, typer.Option("--nu", help="Poisson's ratio nu [-] (overrides --material).")
    ] = None,
    alpha: Annotated[
        float | None,
        typer.Option(
            "--alpha", help="Linear thermal expansion alpha [1/K] (overrides --material)."
        ),
    ] = None,
    target: Annotated[
        str | None,
        typer.Option(
            "--target",
            help="Inverse: target stress [kPa] (comma list); prints the dT [K] that reaches it.",
        ),
    ] = None,
    delta: Annotated[
        bool, typer.Option("--delta", help="Show dp = p_{T+dT} - p_T [kPa] instead of p_{T+dT}.")
    ] = False,
    digits: Annotated[
        int, typer.Option("--digits", min=0, max=12, help="Decimals printed (table only).")
    ] = 1,
    as_json: Annotated[
        bool, typer.Option("--json", help="Print machine-readable JSON (full precision).")
    ] = False,
) -> None:
    """Predict p_{T+dT} [kPa] after heating by dT [K] with particle centres fixed (eq. 14).

    Stresses in kPa, temperatures in K, G in GPa, alpha in 1/K. Example (Table 2):
    thermodem predict --packing fcc --pT 10,100,1000 --dT 0,1,10,50
    """
    from thermodem import predict as pr
    from thermodem.theory import TheoryInputError

    p_T = _floats(pT, "--pT")
    targets = _floats(target, "--target")
    if targets is not None and dT is not None:
        _fail("give --dT (forward) or --target (inverse), not both")
    dTs = _floats(dT, "--dT") if dT is not None else [1.0, 10.0, 50.0]
    names = [n for n in packing.split(",") if n.strip()] if packing else None
    try:
        mat = pr.material(material, G, nu, alpha)
        packs = pr.packings(names, e, Z)
        if targets is None:
            rows = pr.forward(mat, packs, p_T, dTs)
        else:
            rows = pr.inverse(mat, packs, p_T, targets)
    except (TheoryInputError, ValueError) as exc:
        _fail(str(exc))
    if as_json:
        import json

        sys.stdout.write(json.dumps(pr.as_json(mat, rows, targets is not None), indent=2) + "\n")
        return
    from rich.console import Console

    Console().print(
        pr.render(mat, packs, rows, inverse_mode=targets is not None, delta=delta, digits=digits)
    )


@app.command()
def validate(
    cards: Annotated[
        list[Path], typer.Argument(help="Experiment card(s) (YAML) to check.", show_default=False)
    ],
) -> None:
    """Check experiment cards: print every problem (file:line: yaml.path: reason); exit 2 on any.

    Writes nothing."""
    from thermodem.card import CardProblem, card_problems

    n_bad = 0
    for path in cards:
        try:
            text = path.read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError) as exc:
            problems = [CardProblem(str(path), "", None, f"cannot read the card: {exc}")]
            card = None
        else:
            card, problems = card_problems(text, str(path))
        if problems:
            n_bad += 1
            for p in problems:
                typer.echo(str(p))
        elif card is not None:
            typer.echo(
                f"{path}: ok ({len(card.samples)} sample(s), {len(card.compression.p_T_kPa)} p_T, "
                f"{len(card.heating.dT_K)} dT, modes {'/'.join(card.heating.modes)})"
            )
    if n_bad:
        typer.echo(f"{n_bad} of {len(cards)} card(s) invalid", err=True)
        raise typer.Exit(EXIT_PROBLEM)


@app.command()
def schema(
    out: Annotated[Path, typer.Option("--out", help="Where to write the JSON schema.")] = Path(
        "schemas/experiment.schema.json"
    ),
    check: Annotated[
        bool, typer.Option("--check", help="Write nothing; exit 1 if the file is stale.")
    ] = False,
) -> None:
    """Write the JSON schema of experiment cards (for editors: yaml-language-server)."""
    from thermodem.card import schema_json

    text = schema_json()
    if check:
        current = out.read_text(encoding="utf-8") if out.exists() else None
        if current != text:
            typer.echo(f"{out} is stale; run: thermodem schema", err=True)
            raise typer.Exit(1)
        typer.echo(f"{out} is up to date")
        return
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name(out.name + ".tmp")
    tmp.write_text(text, encoding="utf-8")
    tmp.replace(out)
    typer.echo(f"wrote {out}")


def main() -> None:  # pragma: no cover - console entry point alternative
    app()


if __name__ == "__main__":  # pragma: no cover
    app()
