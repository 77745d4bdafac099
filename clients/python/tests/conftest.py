"""One real loader-gym server for the suite (the binary built from this checkout)."""

import pytest

from loader_gym import Connection


@pytest.fixture(scope="session")
def server():
    conn = Connection()  # starts `loader-gym serve` on a free loopback port
    yield conn
    conn.close()


@pytest.fixture
def address(server):
    return server.address
