"""Shared fixtures: the CLI binary the package is compared with, and unique
temporary folders (pytest's tmp_path)."""
import os
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def binary() -> str:
    b = os.environ.get("ROTORSWEEP_BIN") or str(
        Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target")) / "release" / "rotorsweep")
    if not Path(b).is_file():
        pytest.fail(f"the rotorsweep CLI is needed for the comparison: {b} does not exist "
                    "(cargo build --release, or set ROTORSWEEP_BIN)")
    return b
