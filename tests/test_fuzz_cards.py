"""Property-based fuzzing of the card loader (issue 21): random YAML text, random structures and
random mutations of the shipped cards (experiments/*.yaml).

Every example must end as a valid card or as problems that each name file:line; never a
traceback, never more than a second (Hypothesis's deadline). Derandomized (a fixed sequence of
examples, reproducible in CI); the four properties take ~15 s together.
"""

from __future__ import annotations

import copy
import re
import tempfile
from pathlib import Path

import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from typer.testing import CliRunner

from thermodem.card import ExperimentCard, card_problems
from thermodem.cli import app

ROOT = Path(__file__).resolve().parents[1]
CARDS = [p.read_text(encoding="utf-8") for p in sorted((ROOT / "experiments").glob("*.yaml"))]
DATA = [yaml.load(text, Loader=yaml.CSafeLoader) for text in CARDS]
LOCATED = re.compile(r"^fuzz\.yaml:\d+: .+: .+$", re.DOTALL)
FUZZ = settings(
    deadline=1000,  # ms: no example may take a second
    derandomize=True,
    suppress_health_check=[HealthCheck.too_slow],
)

YAML_ALPHABET = (
    "abcdefgkmnpstxyzAGTZ_0123456789.-+eE :,[]{}&*!|>'\"#%@`?\n\n\n  \t~\\/<=\x00\x1b\x85é∆"
)
SCALARS = [
    "0", "-1", "1e300", "-1e300", "1e-300", ".inf", ".nan", "1_000", "0x1F", "0o17", "1:20",
    "9" * 5000, "2001-13-45", "2001-01-01", "null", "~", "true", "no", "''", '""', "[]", "{}",
    "[1, 2, 3]", "{a: 1}", "*a", "&a 1", "!!str 3", "!!int x", "!!float y", "!!binary AAAA",
    "!!python/object/apply:os.system ['true']", "!!set {a, b}", "..", ".", "CON", "n" * 300,
    "'a\\0b'", '"a\\0b"', "-", "? x", "|\n  block", ">-\n  folded", "\"\\x00\"", "a: b: c",
]  # fmt: skip


def _mutate(text: str, ops: list[tuple[int, int, str]]) -> str:
    """Apply (kind, position, payload) edits to the lines of ``text``."""
    lines = text.splitlines()
    for kind, pos, payload in ops:
        if not lines:
            lines = [payload]
            continue
        i = pos % len(lines)
        line = lines[i]
        if kind == 0:  # replace the value after the first ':'
            key, sep, _ = line.partition(":")
            lines[i] = f"{key}: {payload}" if sep else payload
        elif kind == 1:
            del lines[i]
        elif kind == 2:
            lines.insert(i, lines[(pos // 7) % len(lines)])  # duplicate another line here
        elif kind == 3:
            cut = pos % (len(line) + 1)
            lines[i] = line[:cut] + payload + line[cut:]
        elif kind == 4:  # indentation shifted
            lines[i] = line[2:] if line.startswith("  ") else "  " + line
        else:
            lines[i] = payload
    return "\n".join(lines) + "\n"


mutations = st.lists(
    st.tuples(
        st.integers(0, 5),
        st.integers(0, 10_000),
        st.one_of(st.sampled_from(SCALARS), st.text(YAML_ALPHABET, max_size=12)),
    ),
    min_size=1,
    max_size=4,
)

leaves = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(-(2**70), 2**70),
    st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=20),
)
documents = st.recursive(
    leaves,
    lambda kids: st.one_of(
        st.lists(kids, max_size=5),
        st.dictionaries(st.one_of(st.text(max_size=8), leaves), kids, max_size=5),
    ),
    max_leaves=25,
)


def check(text: str) -> None:
    """The property: a valid card (that round-trips), or located problems; never an exception."""
    card, problems = card_problems(text, "fuzz.yaml")
    if card is not None:
        assert problems == []
        # the dump is the canonical card (a material preset's name is not in it, its values are)
        dump = card.model_dump()
        assert ExperimentCard.model_validate(dump).model_dump() == dump
        return
    assert problems, "no card and no problem"
    for p in problems:
        assert p.line is not None and p.line >= 1, p
        assert LOCATED.match(str(p)), str(p)


@settings(FUZZ, max_examples=300)
@given(st.text(YAML_ALPHABET, max_size=300))
def test_random_yaml_text(text):
    check(text)


@settings(FUZZ, max_examples=300)
@given(st.sampled_from(CARDS), mutations)
def test_mutated_shipped_cards(card, ops):
    check(_mutate(card, ops))


@settings(FUZZ, max_examples=150)
@given(st.sampled_from(DATA), st.lists(st.tuples(st.integers(0, 10_000), documents), max_size=3))
def test_shipped_cards_with_random_values(card, replacements):
    """Valid YAML throughout: a leaf or section of a shipped card replaced by random data."""
    data = copy.deepcopy(card)
    for pos, value in replacements:
        section = list(data)[pos % len(data)]
        sub = data[section]
        if isinstance(sub, dict) and sub:
            sub[list(sub)[pos % len(sub)]] = value
        else:
            data[section] = value
    check(yaml.dump(data, Dumper=yaml.CSafeDumper, allow_unicode=True, sort_keys=False))


_DIR = Path(tempfile.mkdtemp(prefix="thermodem-fuzz-"))


@settings(FUZZ, max_examples=40)
@given(st.sampled_from(CARDS), mutations)
def test_validate_command_on_mutated_files(card, ops):
    """Through ``thermodem validate``: exit 0 or 2, every line located, never a traceback."""
    path = _DIR / "fuzz.yaml"
    path.write_text(_mutate(card, ops), encoding="utf-8")
    res = CliRunner().invoke(app, ["validate", str(path)])
    assert res.exit_code in (0, 2), (res.exit_code, res.output)
    assert res.exception is None or isinstance(res.exception, SystemExit), res.exception
    if res.exit_code == 2:
        for line in res.stdout.splitlines():
            assert re.match(rf"^{re.escape(str(path))}:\d+: .+: .+$", line), line
