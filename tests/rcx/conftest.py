"""One emulated RCX for the whole session (`make test-rcx`): tests/rcx_rig.py."""

from __future__ import annotations

from collections.abc import Iterator

import pytest

from tests.rcx_rig import Rig, started_rig


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    """One worker holds the one emulated RCX (pytest-xdist --dist loadgroup):
    its tests share the session's brickEmu, in collection order."""
    for item in items:
        if "tests/rcx/" in item.nodeid:
            item.add_marker(pytest.mark.xdist_group("rcx"))


@pytest.fixture(scope="session")
def rig(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Rig]:
    with started_rig(tmp_path_factory.mktemp("rcx")) as r:
        yield r
