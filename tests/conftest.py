"""Shared test fixtures: where the reference data lives (inside the repository)."""

from __future__ import annotations

from pathlib import Path

import pytest

from wheelrail_mj.profiles.builtin import DATA_PROFILES

REPO = Path(__file__).resolve().parents[1]
# Test-only reference data, each file with its source and licence in tests/reference/README.md.
REFERENCE = REPO / "tests" / "reference"


@pytest.fixture(scope="session")
def reference_dir() -> Path:
    """tests/reference/: a missing folder is a broken checkout, so an error, never a skip."""
    if not REFERENCE.is_dir():
        raise FileNotFoundError(f"reference data folder {REFERENCE} is missing from the checkout")
    return REFERENCE


@pytest.fixture(scope="session")
def profiles_dir() -> Path:
    """The measured example profiles shipped with the package (wheelrail_mj/data/profiles/)."""
    if not DATA_PROFILES.is_dir():
        raise FileNotFoundError(f"profile data folder {DATA_PROFILES} is missing")
    return DATA_PROFILES
