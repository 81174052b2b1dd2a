"""The paper's tables as package data (``paper.yaml``, copied from ``../shared/paper/tables.yaml``)."""

from __future__ import annotations

from functools import lru_cache
from importlib import resources
from typing import Any


@lru_cache(maxsize=1)
def paper() -> dict[str, Any]:
    """The reference tables of Morimoto et al., parsed with ``yaml.safe_load`` semantics
    (plus YAML 1.2 floats: ``29.0e9`` is a number).

    Keys as in the file: ``material``, ``samples``, ``protocol``, ``table2_analytical_p_kPa``, ...;
    rows are keyed by p_T [kPa] then dT [K] (integers)."""
    from thermodem._yaml import safe_load

    text = resources.files(__name__).joinpath("paper.yaml").read_text(encoding="utf-8")
    return safe_load(text)
