"""Published reference data of the validation cases, one folder per scene kind
(``validation/<kind>/<source>.csv``: a ``#`` header naming the publication,
the figure and the dimensionless variables, then a CSV table with a header
row). :func:`published` reads one table."""
from __future__ import annotations

from pathlib import Path

DATA_DIR = Path(__file__).resolve().parent

__all__ = ["DATA_DIR", "published", "source_note"]


def _path(kind: str, name: str) -> Path:
    path = DATA_DIR / kind / f"{name}.csv"
    if not path.is_file():
        raise FileNotFoundError(f"no published data {kind}/{name}.csv")
    return path


def published(kind: str, name: str) -> dict:
    """The columns of ``validation/<kind>/<name>.csv`` as numpy arrays by
    header name."""
    import numpy as np
    lines = [ln for ln in _path(kind, name).read_text(encoding="utf-8").splitlines()
             if ln.strip() and not ln.lstrip().startswith("#")]
    names = [h.strip() for h in lines[0].split(",")]
    rows = np.array([[float(v) for v in ln.split(",")] for ln in lines[1:]])
    return {n: rows[:, k] for k, n in enumerate(names)}


def source_note(kind: str, name: str) -> str:
    """The ``#`` header of a table (its source), as one string."""
    return " ".join(ln.lstrip("# ").strip() for ln in
                    _path(kind, name).read_text(encoding="utf-8").splitlines()
                    if ln.lstrip().startswith("#"))
