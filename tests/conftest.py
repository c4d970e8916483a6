import os

import pytest

EXTENSIVE = bool(os.environ.get("STICKSLIP_EXTENSIVE"))


def pytest_collection_modifyitems(config, items):
    """Long physics checks carry @pytest.mark.extensive and run with STICKSLIP_EXTENSIVE=1."""
    if EXTENSIVE or config.getoption("-m") == "extensive":
        return
    skip = pytest.mark.skip(reason="extensive check: set STICKSLIP_EXTENSIVE=1 to run")
    for item in items:
        if "extensive" in item.keywords:
            item.add_marker(skip)
