"""The global attributes of an atlas or a chunk file: where it comes from (CF conventions, the
scene, the settings, the package version and git commit, the time made), and which of them
are volatile (left out when two files are compared).
"""
import datetime as _dt
import json
from pathlib import Path

import numpy as np

from .. import __version__
from ..integrators import METHODS

# Attributes that depend on how and when an atlas was made, not on the scene: left out when
# atlases are compared for identity.
VOLATILE_ATTRS = ("history", "date_created", "mpi_size", "n_chunks", "chunk_keys", "chunk_index",
                  "chunk_key", "host", "timing", "schedule", "mpi_library",
                  "content_sha256")     # covers wall_s, a timing variable
CONVENTIONS = "CF-1.10"
# The model and the methods an atlas is computed with (CF ``references``).
MODEL_REFERENCE = ("Awrejcewicz J., Olejnik P. (2003) Stick-slip dynamics of a two-degree-of-freedom system, "
                   "Int. J. Bifurcation Chaos 13(4), 843-861 (Eq. (7); two printing errors fixed: docs/model.md)")
ANALYSIS_REFERENCES = (
    "Lyapunov exponents: Benettin G., Galgani L., Giorgilli A., Strelcyn J.-M. (1980) Meccanica 15, 9-30; "
    "Shimada I., Nagashima T. (1979) Prog. Theor. Phys. 61, 1605",
    "standard errors by batch means: Flyvbjerg H., Petersen H.G. (1989) J. Chem. Phys. 91, 461",
    "quasi-periodicity by weighted Birkhoff averages: Das S., Saiki Y., Sander E., Yorke J.A. (2017) "
    "Nonlinearity 30, 4111",
    "Kaplan-Yorke dimension: Kaplan J.L., Yorke J.A. (1979) Lect. Notes Math. 730, 204",
)
EXACT_REFERENCE = ("event-driven Filippov model with saltation matrices: Leine R.I., Nijmeijer H. (2004) Dynamics "
                   "and Bifurcations of Non-Smooth Mechanical Systems, Springer")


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


def references(scene):
    """CF ``references``: the paper of the model (for the stick-slip systems), the integration
    methods the scene's ``method`` may use, and the analyses' methods; one per line."""
    refs = [MODEL_REFERENCE] if scene.system.name.startswith("stickslip") else []
    method = scene.settings.method
    names = {"auto": ("dp5", "rodas5p"), "switch": ("dp5", "rodas5p")}.get(method, (method,))
    refs += [f"{METHODS[n].summary}: {METHODS[n].tableau.reference}" for n in names if n in METHODS]
    if method == "exact" or (method == "auto" and scene.system.exact):
        refs.append(EXACT_REFERENCE)
    return "\n".join(refs + list(ANALYSIS_REFERENCES))


def long_name(system, name, kind="parameter"):
    """A swept axis's CF long_name: the system's description of the parameter where it has one
    (``PARAM_LONG_NAMES`` of its module), else what it is and its name."""
    if kind == "state":
        return f"initial state {name}"
    return getattr(getattr(system, "module", None), "PARAM_LONG_NAMES", {}).get(name) or \
        f"parameter {name} of system {system.name}"


def _now():
    return _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")


def provenance(scene, command):
    """Global attributes: conventions, title, source, history, the scene, every fixed parameter,
    the settings and what was computed, the git commit, the time made."""
    now = _now()
    attrs = {
        "Conventions": CONVENTIONS,
        "title": scene.title,
        "references": references(scene),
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
