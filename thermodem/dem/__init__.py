"""The Numba DEM engine.

Its kernels are compiled with ``cache=True`` into a directory keyed by a hash of every thermodem
source file. Numba invalidates a cached function only when *its own* file changes, so a kernel
that calls or inlines one from another file (``integrate.run_steps`` calls
``contact.pair_forces``) would otherwise keep stale machine code after an edit; this happened:
a campaign ran with a reverted pair kernel and could not be reproduced bit for bit. A
``NUMBA_CACHE_DIR`` set by the user wins.
"""

from __future__ import annotations

import hashlib
import os
import sys
from pathlib import Path


def source_key(root: Path) -> str:
    """Hash of the names and contents of every ``*.py`` file under ``root``."""
    h = hashlib.sha256()
    for p in sorted(root.rglob("*.py")):
        h.update(p.relative_to(root).as_posix().encode())
        h.update(b"\0")
        h.update(p.read_bytes())
    return h.hexdigest()[:16]


def _use_source_keyed_cache() -> None:
    if os.environ.get("NUMBA_CACHE_DIR"):
        return
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    path = os.path.join(base, "thermodem", "numba", source_key(Path(__file__).parent.parent))
    if "numba" in sys.modules:  # already configured: the kernels are not decorated yet
        sys.modules["numba"].config.CACHE_DIR = path
    else:
        os.environ["NUMBA_CACHE_DIR"] = path


_use_source_keyed_cache()
