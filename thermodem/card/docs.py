"""docs/cards.md, the reference of every card field, generated from the pydantic models.

``cards_markdown`` walks ``ExperimentCard`` field by field (depth first, in declaration order) and
writes one section per sub-model (where it sits in the YAML, its docstring) with one table row per
field: name, type, unit, default, constraints, meaning. The unit is the first bracketed group of
the field's description without a comma (``[kPa]``, ``[-]``, ``[time steps]``); constraints come
from the field's metadata (``gt``, ``le``, ``min_length``, ``pattern``). Nothing here is written by
hand, so the file cannot drift from the models: tests/test_docs_cards.py fails when it is stale.

Regenerate with ``thermodem schema --docs`` (or ``python -m thermodem.card.docs``); check with
``thermodem schema --docs --check``.
"""

from __future__ import annotations

import inspect
import re
import sys
import types
import typing
from pathlib import Path
from typing import Any, Literal

from pydantic import BaseModel
from pydantic.fields import FieldInfo
from pydantic_core import PydanticUndefined

from thermodem.card.experiment import ExperimentCard
from thermodem.card.guard import LIMITS_MARKDOWN
from thermodem.card.numerics import PRESETS

DOCS_PATH = Path("docs/cards.md")

_UNIT = re.compile(r"\[([^\],]*)\]")
_CONSTRAINTS = (
    ("gt", "> {}"),
    ("ge", ">= {}"),
    ("lt", "< {}"),
    ("le", "<= {}"),
    ("min_length", "at least {} item(s)"),
    ("max_length", "at most {} item(s)"),
    ("pattern", "matches `{}`"),
)


def _cell(text: str) -> str:
    """A markdown table cell: pipes escaped, no line breaks."""
    return " ".join(str(text).split()).replace("|", "\\|")


def _models_in(annotation: Any) -> list[type[BaseModel]]:
    """The card models an annotation refers to (``SampleCard``, ``list[SampleCard]``, unions)."""
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return [annotation]
    out: list[type[BaseModel]] = []
    for arg in typing.get_args(annotation):
        out += _models_in(arg)
    return out


def _type_name(annotation: Any) -> str:
    """``float``, ``list[float]``, ``'fix' | 'release'``, ``MaterialCard``, ``int | null``."""
    origin = typing.get_origin(annotation)
    args = typing.get_args(annotation)
    if annotation is type(None):
        return "null"
    if origin is Literal:
        return " | ".join(repr(a) for a in args)
    if origin in (typing.Union, types.UnionType):
        return " | ".join(_type_name(a) for a in args)
    if origin is typing.Annotated:
        return _type_name(args[0])
    if origin is list:
        return f"list[{_type_name(args[0])}]"
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return f"[{annotation.__name__}](#{annotation.__name__.lower()})"
    if isinstance(annotation, type):
        return annotation.__name__
    return str(annotation)


def _default(field: FieldInfo) -> str:
    if field.is_required():
        return "required"
    if field.default_factory is list:
        return "[] (none)"
    if field.default_factory is not None:
        return "(section defaults)"
    if field.default is None:
        return "null"
    if field.default is PydanticUndefined:  # pragma: no cover - pydantic marks these required
        return "required"
    if isinstance(field.default, str):
        return repr(field.default)
    if isinstance(field.default, float):
        return f"{field.default:g}"
    return str(field.default)


def _constraints(field: FieldInfo) -> str:
    found: list[str] = []
    for meta in field.metadata:
        for attr, fmt in _CONSTRAINTS:
            value = getattr(meta, attr, None)
            if value is not None:
                found.append(fmt.format(f"{value:g}" if isinstance(value, float) else value))
    if field.discriminator:
        found.append(f"chosen by `{field.discriminator}`")
    return ", ".join(found)


def _unit(description: str) -> str:
    m = _UNIT.search(description)
    return m.group(1) if m else ""


def _walk(model: type[BaseModel], path: str, seen: dict[type[BaseModel], list[str]]) -> None:
    """Record every model reachable from ``model`` with the YAML paths it sits at (depth first)."""
    seen.setdefault(model, []).append(path)
    for name, field in model.model_fields.items():
        sub = f"{path}.{name}" if path else name
        if typing.get_origin(field.annotation) is list:
            sub += "[]"
        for child in _models_in(field.annotation):
            _walk(child, sub, seen)


def _section(model: type[BaseModel], paths: list[str]) -> list[str]:
    where = ", ".join(f"`{p}`" if p else "the top level of the card" for p in paths)
    lines = [f"## {model.__name__}", "", f"At {where}.", ""]
    lines += [" ".join(inspect.cleandoc(model.__doc__ or "").split()), ""]
    lines += [
        "| field | type | unit | default | constraints | meaning |",
        "|---|---|---|---|---|---|",
    ]
    for name, field in model.model_fields.items():
        desc = field.description or ""
        row = [
            f"`{name}`",
            _type_name(field.annotation),
            _unit(desc),
            _default(field),
            _constraints(field),
            desc,
        ]
        lines.append("| " + " | ".join(_cell(c) for c in row) + " |")
    return lines + [""]


def _presets() -> list[str]:
    keys = sorted({k for p in PRESETS.values() for k in p})
    lines = [
        "## Numerics presets",
        "",
        "`numerics: {preset: NAME}` fills these fields where the card does not set them.",
        "",
        "| preset | " + " | ".join(f"`{k}`" for k in keys) + " |",
        "|---" * (len(keys) + 1) + "|",
    ]
    for name, values in PRESETS.items():
        cells = [f"{values[k]:g}" if k in values else "" for k in keys]
        lines.append(f"| `{name}` | " + " | ".join(cells) + " |")
    return lines + [""]


def cards_markdown() -> str:
    """The whole docs/cards.md text (trailing newline)."""
    seen: dict[type[BaseModel], list[str]] = {}
    _walk(ExperimentCard, "", seen)
    lines = [
        "# Experiment cards: every field",
        "",
        (
            "<!-- Generated from the pydantic models in thermodem/card/ by `thermodem schema"
            " --docs`; do not edit by hand (tests/test_docs_cards.py checks it). -->"
        ),
        "",
        (
            "A card is a YAML mapping of the sections below (the JSON schema for editors is "
            "schemas/experiment.schema.json). Units are in the field names and the unit column; "
            "'-' is dimensionless. `thermodem validate CARD` reports every problem as "
            "`file:line: path: reason`."
        ),
        "",
        *LIMITS_MARKDOWN.splitlines(),
        "",
    ]
    for model, paths in seen.items():
        lines += _section(model, paths)
    lines += _presets()
    return "\n".join(lines).rstrip("\n") + "\n"


def write_or_check(path: Path, text: str, check: bool) -> tuple[int, str]:
    """Write ``text`` to ``path`` atomically, or (``check``) compare: (exit code, message).

    Shared by ``thermodem schema`` (the JSON schema, ``--docs``: this file) and ``main``."""
    if check:
        command = f"thermodem schema{' --docs' if path.suffix == '.md' else ''}"
        if not path.is_file():
            return 1, f"{path} is missing (run from the repository root?); write it: {command}"
        if path.read_text(encoding="utf-8") != text:
            return 1, f"{path} is stale; run: {command}"
        return 0, f"{path} is up to date"
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(text, encoding="utf-8")
    tmp.replace(path)
    return 0, f"wrote {path}"


def main(argv: list[str] | None = None) -> int:
    """``python -m thermodem.card.docs [--check] [PATH]``: write (or check) docs/cards.md."""
    args = list(sys.argv[1:] if argv is None else argv)
    rest = [a for a in args if a != "--check"]
    code, message = write_or_check(
        Path(rest[0]) if rest else DOCS_PATH, cards_markdown(), "--check" in args
    )
    print(message, file=sys.stderr if code else sys.stdout)
    return code


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
