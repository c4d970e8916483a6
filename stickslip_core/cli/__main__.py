"""``python -m stickslip_core.cli``: the ``stickslip`` console script."""
import sys

from . import main

sys.exit(main())
