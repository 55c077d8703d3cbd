import os
import pathlib
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
BUILD = pathlib.Path(os.environ.get("SEQALLOC_BUILD_DIR", ROOT / "build"))


def _pydeps():
    """The real PettingZoo and Gymnasium (shared/pydeps/README.md): $SEQALLOC_PYDEPS, else
    <repo>/../shared/pydeps when it is there; SEQALLOC_PYDEPS=none runs without them (the
    package's own spaces and a plain base class, python_pytest_fallback)."""
    given = os.environ.get("SEQALLOC_PYDEPS")
    if given == "none":
        return None
    path = pathlib.Path(given) if given else ROOT.parent / "shared" / "pydeps"
    if (path / "pettingzoo").is_dir() and (path / "gymnasium").is_dir():
        return path
    if given:
        raise pytest.UsageError(f"SEQALLOC_PYDEPS = {given}: no pettingzoo/ and gymnasium/ there")
    return None


# Before any test module imports seqalloc.env: it picks its base class and spaces then.
PYDEPS = _pydeps()
if PYDEPS is not None:
    sys.dont_write_bytecode = True  # the folder is read-only in CI
    sys.path.insert(0, str(PYDEPS))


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
