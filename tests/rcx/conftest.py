"""One emulated RCX for the whole session (`make test-rcx`): tests/rcx_rig.py."""

from __future__ import annotations

from collections.abc import Iterator

import pytest

from tests.rcx_rig import Rig, started_rig


@pytest.fixture(scope="session")
def rig(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Rig]:
    with started_rig(tmp_path_factory.mktemp("rcx")) as r:
        yield r
