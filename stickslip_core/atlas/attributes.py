"""The global attributes of an atlas or a chunk file: where it comes from (CF conventions, the
scene, the settings, the package version and git commit, the time made), and which of them
are volatile (left out when two files are compared).
"""
import datetime as _dt
import json
from pathlib import Path

import numpy as np

from .. import __version__

# Attributes that depend on how and when an atlas was made, not on the scene: left out when
# atlases are compared for identity.
VOLATILE_ATTRS = ("history", "date_created", "mpi_size", "n_chunks", "chunk_keys", "chunk_index",
                  "chunk_key", "host", "timing", "schedule", "mpi_library",
                  "content_sha256")     # covers wall_s, a timing variable
CONVENTIONS = "CF-1.8"


def git_commit(root=None):
    """Commit of the checkout the package runs from, or of ``root`` (read from .git, no git
    process; a linked worktree's branch too), or ''."""
    try:
        root = Path(root) if root else Path(__file__).resolve().parents[2]   # above stickslip_core/atlas/
        git = root / ".git"
        if git.is_file():       # a worktree: "gitdir: PATH"
            git = Path(git.read_text().split(":", 1)[1].strip())
        head = (git / "HEAD").read_text().strip()
        if not head.startswith("ref:"):
            return head
        ref = head.split(":", 1)[1].strip()
        if (git / "commondir").is_file():      # a worktree's branches live in the main repository
            git = (git / (git / "commondir").read_text().strip()).resolve()
        if (git / ref).is_file():
            return (git / ref).read_text().strip()
        packed = git / "packed-refs"
        if packed.is_file():
            for line in packed.read_text().splitlines():
                if line.endswith(" " + ref):
                    return line.split()[0]
    except (OSError, IndexError):
        pass
    return ""


def _now():
    return _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")


def provenance(scene, command):
    """Global attributes: conventions, title, source, history, the scene, every fixed parameter,
    the settings and what was computed, the git commit, the time made."""
    now = _now()
    attrs = {
        "Conventions": CONVENTIONS,
        "title": scene.title,
        "source": f"stickslip {__version__}",
        "history": f"{now}: {command}",
        "date_created": now,
        "scene_name": scene.name,
        "scene": scene.to_yaml(),
        "system": scene.system.name,
        "mode": scene.mode,
        "swept": " ".join(a.name for a in scene.axes),
        "settings": json.dumps(scene.settings.to_dict(), sort_keys=True),
        "needs": json.dumps(scene.needs.to_list()),
        "exponents": np.int64(scene.settings.exponents),
        "x0": np.asarray(scene.x0, float),
        "state_names": " ".join(scene.system.state_names),
    }
    if scene.system.plugin:       # a system from outside the package: which equations, and whose
        attrs["system_fingerprint"] = scene.system.fingerprint
        attrs["system_reference"] = scene.system.reference
    if scene.mode == "follow":
        attrs["follow_axis"] = scene.follow_axis
        attrs["follow_directions"] = " ".join(scene.directions)
    for k, v in scene.fixed.items():
        attrs[k] = float(v)
    commit = git_commit()
    if commit:
        attrs["git_commit"] = commit
    return attrs
