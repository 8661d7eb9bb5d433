"""Options of the import tests (run_pytest.py passes them): --trainer BIN."""
import pytest


def pytest_addoption(parser):
    parser.addoption("--trainer", required=True, help="the vte-trainer binary")


@pytest.fixture(scope="session")
def trainer(request):
    return request.config.getoption("--trainer")
