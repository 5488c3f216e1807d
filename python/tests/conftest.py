"""Shared fixtures: the Rust commands the package is checked against (``harness``, ``plant``),
from ``CYBEROCTOPUS_BIN`` (a folder; ``cargo xtask test`` sets it) or built here with cargo."""

import json
import os
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def bin_dir() -> Path:
    folder = os.environ.get("CYBEROCTOPUS_BIN")
    if folder:
        return Path(folder)
    cargo = os.environ.get("CARGO", "cargo")
    subprocess.run(
        [cargo, "build", "--release", "-q", "-p", "harness", "-p", "plant"],
        cwd=ROOT,
        check=True,
    )
    return ROOT / "target" / "release"


@pytest.fixture(scope="session")
def root() -> Path:
    return ROOT


@pytest.fixture(scope="session")
def command_json(bin_dir):
    """Runs one of the Rust commands (`harness design …`, `plant simulate …`) and returns the
    JSON object it prints last."""

    def run(program: str, *args: str):
        out = subprocess.run(
            [str(bin_dir / program), *args], check=True, capture_output=True, text=True
        ).stdout
        return json.loads(out.strip().splitlines()[-1])

    return run
