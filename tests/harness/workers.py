"""Worker functions for the explorer's job tests: importable in a fresh (spawned) interpreter
without the package's heavy modules."""
import json
import time
from pathlib import Path


def sleeper(seconds, outdir):
    """Take ``seconds``, then write a result as the explorer's workers do."""
    time.sleep(seconds)
    (Path(outdir) / "result.json").write_text(json.dumps({"ok": True, "slept": seconds}))
