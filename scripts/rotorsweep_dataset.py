"""Small helpers shared by the analysis examples: where a sweep's tables are
and which mode of each baseline is the first torsion mode."""
from __future__ import annotations

import json
from pathlib import Path


def table_glob(dataset: Path, table: str) -> str:
    """Glob of the finished part files of one table. Temporary parts of a
    running or killed sweep are hidden (`.part-….parquet.tmp`) and never match."""
    return str(Path(dataset) / table / "*.parquet")


def manifest(dataset: Path) -> dict:
    return json.loads((Path(dataset) / "manifest.json").read_text())
