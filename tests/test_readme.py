"""The README's set-up commands, pasted outputs and example card stay true."""

from __future__ import annotations

import re
import shlex
from pathlib import Path

import pytest
from typer.testing import CliRunner

from thermodem.card import parse_card
from thermodem.cli import app

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text()
BLOCKS = re.findall(r"```console\n\$ (thermodem predict[^\n]*)\n(.*?)```", README, re.DOTALL)


def test_readme_opens_with_the_two_setup_commands():
    first = re.search(r"```bash\n(.*?)```", README, re.DOTALL).group(1).splitlines()
    assert first == [
        "pip install -e . && thermodem run experiments/quickstart.yaml",
        'pip install -e ".[test,cluster]" && python -m pytest -q',
    ]
    ci = (ROOT / ".ci" / "run").read_text()
    assert 'pip install -e ".[test,cluster]"\npython -m pytest -q\nruff check .\n' in ci


def test_readme_has_the_predict_examples():
    assert [cmd for cmd, _ in BLOCKS][:2] == [
        "thermodem predict --pT 100 --dT 10",
        "thermodem predict --packing fcc,sc --pT 10,100,1000 --dT 0,1,10,50",
    ]


@pytest.mark.parametrize(("cmd", "expected"), BLOCKS, ids=[c for c, _ in BLOCKS])
def test_readme_predict_output_is_real(cmd, expected, monkeypatch):
    monkeypatch.chdir(ROOT)  # the README's paths (examples/...) are relative to the project
    res = CliRunner().invoke(app, shlex.split(cmd)[1:], env={"COLUMNS": "80"})
    assert res.exit_code == 0

    def norm(text: str) -> list[str]:
        return [line.rstrip() for line in text.strip().splitlines()]

    assert norm(res.stdout) == norm(expected)


def test_readme_example_card_is_valid():
    text = re.search(r"```yaml\n(.*?)```", README, re.DOTALL).group(1)
    card = parse_card(text, "README.md")
    assert [s.name for s in card.samples] == ["fcc", "random400"]
