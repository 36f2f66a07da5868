"""Shared fixtures of the impmap Python tests.

The tests compare the package with the Rust side through the ``impmap`` binary (built from the
same checkout): its ``summary.json``, ``timeseries.csv`` and ``--json`` outputs. The binary is
``$IMPMAP_BIN`` or ``target/release/impmap``; tools/test-suites/python.sh builds it and sets
``IMPMAP_REQUIRE_BIN=1``, so that a missing binary fails the suite instead of skipping.
"""

import os
import pathlib
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[3]


@pytest.fixture(scope="session")
def root() -> pathlib.Path:
    return ROOT


@pytest.fixture(scope="session")
def impmap_bin() -> pathlib.Path:
    path = pathlib.Path(os.environ.get("IMPMAP_BIN", ROOT / "target" / "release" / "impmap"))
    if not path.is_file():
        if os.environ.get("IMPMAP_REQUIRE_BIN") == "1":
            pytest.fail(f"the impmap binary is missing at {path}")
        pytest.skip(f"the impmap binary is not built ({path}); run cargo build --release")
    return path


@pytest.fixture(scope="session")
def run_bin(impmap_bin):
    def run(*args: str, cwd=None) -> subprocess.CompletedProcess:
        return subprocess.run(
            [str(impmap_bin), *args], cwd=cwd, capture_output=True, text=True, check=False
        )

    return run
