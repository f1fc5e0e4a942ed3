"""Shared fixtures: the built native module and command line, and the
example designs."""
import json
import os
import pathlib
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
BUILD = pathlib.Path(os.environ.get("POPUP_BUILD", ROOT / "build"))
sys.path.insert(0, str(ROOT / "addon" / "popup_book"))

EXAMPLES = sorted((ROOT / "blend_samples" / "designs").glob("*.json"))
BROKEN = ROOT / "tests" / "fixtures" / "designs"


@pytest.fixture(scope="session")
def native():
    import _popup_native
    return _popup_native


@pytest.fixture(scope="session")
def cli():
    binary = BUILD / "popup-book"
    assert binary.exists(), f"build the project first: {binary} is missing"
    return str(binary)


def load(path):
    return json.loads(pathlib.Path(path).read_text())
