"""Run a thermodem command in a fresh interpreter and report which heavy modules it imported."""

from __future__ import annotations

import subprocess
import sys


def cli_in_fresh_python(
    args: list[str], heavy: tuple[str, ...], timeout: float
) -> subprocess.CompletedProcess:
    """``thermodem <args>`` in a new interpreter; its stdout ends with 'HEAVY [...]', the
    modules of ``heavy`` that the command left in sys.modules."""
    code = (
        "import sys\n"
        "from thermodem.cli import app\n"
        "try:\n"
        f"    app({list(args)!r})\n"
        "except SystemExit as e:\n"
        "    assert not e.code, e.code\n"
        f"print('HEAVY', sorted(m for m in {tuple(heavy)!r} if m in sys.modules))\n"
    )
    return subprocess.run(
        [sys.executable, "-c", code], check=False, capture_output=True, text=True, timeout=timeout
    )
