import os
import pathlib

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
BUILD = pathlib.Path(os.environ.get("SEQALLOC_BUILD_DIR", ROOT / "build"))


@pytest.fixture(scope="session")
def root():
    return ROOT


@pytest.fixture(scope="session")
def cli():
    return str(BUILD / "seqalloc")


@pytest.fixture(scope="session")
def case1():
    import seqalloc
    return seqalloc.Scenario.from_file(ROOT / "scenarios" / "case1.ini")
