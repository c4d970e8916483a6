import os

import pytest

from stickslip_core.cli.bench import load, script_path, source_root

EXTENSIVE = bool(os.environ.get("STICKSLIP_EXTENSIVE"))


def pytest_collection_modifyitems(config, items):
    """Long physics checks carry @pytest.mark.extensive and run with STICKSLIP_EXTENSIVE=1."""
    if EXTENSIVE or config.getoption("-m") == "extensive":
        return
    skip = pytest.mark.skip(reason="extensive check: set STICKSLIP_EXTENSIVE=1 to run")
    for item in items:
        if "extensive" in item.keywords:
            item.add_marker(skip)


@pytest.fixture(scope="session")
def paper():
    """``reproduce/paper.py``, the paper's captions as data (a script of the source tree, not a
    module of the package), imported as ``stickslip bench paper`` imports it."""
    if source_root() is None:
        pytest.skip("the source tree (benchmarks/, reproduce/) is not here")
    return load(script_path("paper"))
