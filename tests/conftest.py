"""Session set-up: the engine's kernels are compiled (or found cached) once, before any test.

A fresh clone compiles them here, announced once, instead of inside the
first test that simulates (whose stderr a CLI test may read) or in every
subprocess a test starts.
"""

from __future__ import annotations

import pytest


@pytest.fixture(scope="session", autouse=True)
def compiled_engine() -> None:
    from covproof.model import prepare_engine

    prepare_engine()
