"""Shared pytest fixtures.

``shared_data``: the folder of real third-party recordings (``../shared/data`` relative to the
repository root, see its README), overridable with the environment variable
``WASOU_SHARED_DATA``. Tests that use it are skipped, with the reason stated, when it is absent.
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest

REPO_ROOT = Path(__file__).resolve().parents[1]


def shared_data_path() -> Path:
    """Where the shared real data is expected (env ``WASOU_SHARED_DATA`` or ``../shared/data``)."""
    env = os.environ.get("WASOU_SHARED_DATA")
    return Path(env) if env else REPO_ROOT.parent / "shared" / "data"


@pytest.fixture(scope="session")
def shared_data() -> Path:
    """Path of the shared real data folder; skips the test when it is absent."""
    path = shared_data_path()
    if not path.is_dir():
        pytest.skip(f"shared real data not found at {path} (set WASOU_SHARED_DATA to its location)")
    return path
