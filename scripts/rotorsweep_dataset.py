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


def has_table(dataset: Path, table: str) -> bool:
    """True if the dataset holds finished part files of `table`."""
    return any((Path(dataset) / table).glob("*.parquet"))


def read_table(dataset: Path, table: str, ok_only: bool = True):
    """One table as a polars DataFrame; with `ok_only`, only rows of baselines
    whose status is ok. polars is imported here so that the helpers above stay
    usable without it."""
    import polars as pl

    df = pl.read_parquet(table_glob(dataset, table))
    if ok_only and table != "baselines":
        ok = pl.read_parquet(table_glob(dataset, "baselines")).filter(pl.col("status") == "ok")
        df = df.join(ok.select("baseline_key"), on="baseline_key", how="semi")
    return df


def markdown_table(df, float_format: str = "{:.4g}") -> str:
    """A polars DataFrame as a GitHub markdown table (nulls empty, floats
    through `float_format`, which may also be a dict column → format)."""
    def cell(col: str, v) -> str:
        if v is None:
            return ""
        if isinstance(v, float):
            fmt = float_format.get(col, "{:.4g}") if isinstance(float_format, dict) else float_format
            return fmt.format(v)
        return str(v)

    lines = ["| " + " | ".join(df.columns) + " |", "|" + "|".join("---" for _ in df.columns) + "|"]
    for row in df.iter_rows(named=True):
        lines.append("| " + " | ".join(cell(c, row[c]) for c in df.columns) + " |")
    return "\n".join(lines)
