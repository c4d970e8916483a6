"""The workflow's plan: a validated workflow config turned into the work its rules do.

config (``workflow/schemas/config.schema.yaml``, validated by the caller) -> scenes (each entry
resolved into a ``scene.Scene``: its file, its axes resized, the entry's overrides, the friction
law, what its figures need) -> the chunk table (content keys, unit ranges, files) and every
target, figure, comparison, continuation and point figure the rules ask for. ``build`` reads the
scene and points files the config names and writes nothing, so that the plan can be computed,
and tested, without Snakemake. Every error is an ``InputError`` naming the config key.
"""
import copy
import math
import os
import shutil
import sys
from dataclasses import dataclass
from pathlib import Path

import yaml

from . import atlas
from .errors import InputError
from .scene import Scene, fill_defaults, initial_state, schema as scene_schema, yaml_load
from .systems import get_system

FIGURES = ("bifurcation", "chaos_map", "regime_map", "period_map", "basin_map", "basin_fractions")
# Files `stickslip point --plot DIR --history` writes (render.point_figures), in these formats.
POINT_FIGURES = ("time_history", "phase_portraits", "poincare_map", "exponents")
POINT_FORMATS = ("png", "pdf")
# Figures drawn over a second scene's atlas (the entry's overlay) and along a chosen state.
OVERLAID = ("bifurcation", "basin_fractions")
CONFIG_SCHEMA = Path("workflow") / "schemas" / "config.schema.yaml"     # in the workflow's root


@dataclass(frozen=True)
class ChunkEntry:
    """One chunk file: chunk ``k`` of ``n`` of the scene that produces it (the first scene in
    config order that has it), units [unit_start, unit_stop) of that scene's grid."""
    key: str
    scene: str
    k: int
    n: int
    unit_start: int
    unit_stop: int
    path: str


@dataclass(frozen=True)
class PointEntry:
    """A point figure: the `stickslip point` arguments and the files it writes."""
    args: str
    outputs: tuple


# ------------------------------------------------------------------------------- the commands

def command_dir(name="stickslip", python=sys.executable, path=None):
    """The directory of the ``name`` command the jobs run: beside the Python that runs Snakemake
    (its environment's ``bin``, so ``.venv/bin/snakemake`` needs no activated environment), else
    the first on ``path`` (default ``$PATH``). The rules' shell puts it first on PATH, so that
    ``mpiexec`` comes from the same environment. Not found: an ``InputError`` naming both places."""
    here = Path(python).parent                     # not resolved: a venv's python links elsewhere
    if (here / name).is_file() and os.access(here / name, os.X_OK):
        return str(here)
    path = os.environ.get("PATH", "") if path is None else path
    found = shutil.which(name, path=path)
    if found:
        return str(Path(found).parent)
    raise InputError(f"the `{name}` command",
                     f"not found beside the Python running Snakemake ({here}) nor on PATH ({path or 'empty'})",
                     f"run Snakemake from the environment the package is installed in (.venv/bin/snakemake), "
                     f"or activate it (source .venv/bin/activate)")


# --------------------------------------------------------------------------------- the config

def find_file(path, root):
    """A config path: absolute, or found in the working directory, else in the workflow's root."""
    p = Path(path)
    if p.is_absolute() or p.exists():
        return p
    return Path(root) / p if (Path(root) / p).exists() else p


def with_defaults(config, root):
    """A copy of ``config`` with the config schema's defaults filled in (its own keys and its
    ``$defs``; the scene schema's defaults stay out of the entries' overrides)."""
    sch = yaml.safe_load((Path(root) / CONFIG_SCHEMA).read_text())
    config = copy.deepcopy(config)
    fill_defaults(config, sch, sch["$defs"])
    return config


# --------------------------------------------------------------------------------- scenes

def figure_needs(figures, n_state):
    """What the sweep must compute for ``figures``: (needs, exponents).

    bifurcation: the section points, no tangent vectors; chaos_map: lambda1 (one tangent
    vector); regime_map: the regime from two exponents, so that hyperchaos (two positive) is
    told from chaos; period_map: nothing beyond what every point stores (period, crossings);
    basin_map, basin_fractions: the section points, by which attractors are told apart.
    """
    needs, spectrum = [], 0
    if {"bifurcation", "basin_map", "basin_fractions"} & set(figures):
        needs.append("poincare")
    if "chaos_map" in figures:
        needs.append("lambda_max")
    if "regime_map" in figures:
        needs.append("regime")
        spectrum = min(2, n_state)
    if spectrum:
        needs.append({"spectrum": spectrum})
    exponents = max(spectrum, 1 if ("lambda_max" in needs or "regime" in needs) else 0)
    return needs, exponents


def _resize_axes(doc, grid, field):
    """The scene document's sweep with the entry's ``grid`` applied: NUM keeps an axis's range,
    [START, STOP, NUM] replaces it with a linspace; a swept initial state stays one."""
    axes = {a.get("param", a.get("state")): a for a in doc.get("sweep", [])}
    for param, spec in grid.items():
        if param not in axes:
            raise InputError(f"{field}.grid.{param}", "is not swept by the scene", ", ".join(map(str, axes)))
        axis = axes[param]
        what = "state" if "state" in axis else "param"
        if isinstance(spec, int):
            old = axis.get("linspace") or axis.get("logspace")
            if old is None:
                raise InputError(f"{field}.grid.{param}", "the scene gives this axis as values; give "
                                 "[start, stop, num]", "[start, stop, num]")
            kind = "linspace" if "linspace" in axis else "logspace"
            axes[param] = {what: param, kind: [old[0], old[1], spec]}
        else:
            axes[param] = {what: param, "linspace": list(spec)}
    doc["sweep"] = [axes[a.get("param", a.get("state"))] for a in doc.get("sweep", [])]


def _scene_default(key):
    return scene_schema()["properties"][key]["default"]


def resolve_scene(name, entry, target_default, root):
    """The scene a config entry asks for, as a validated ``Scene``: the scene file, its axes
    resized (``grid``), the entry's params/x0/mode/follow/settings, the needs its figures imply,
    and the settings that follow from them (stop_when_periodic without tangent vectors, the
    exponents' target_stderr with them). Precedence: scene file < figures < config entry.
    Dry friction is the exact model: system stickslip_exact, method exact."""
    field = f"scenes.{name}"
    path = find_file(entry["scene"], root)
    try:
        doc = yaml_load(path.read_text(), source=path, field=f"{field}.scene")
    except OSError as exc:
        raise InputError(f"{field}.scene", f"cannot read {str(path)!r}: {exc.strerror}", "a scene file") from None
    except InputError as exc:
        if exc.field != f"{field}.scene":       # a duplicate key: the key is its field
            raise InputError(f"{field}.scene", f"{path}: {exc}") from None
        raise
    if not isinstance(doc, dict):
        raise InputError(f"{field}.scene", f"{path} is not a YAML mapping", "a scene file")
    doc["name"] = name
    _resize_axes(doc, entry.get("grid", {}), field)
    if "params" in entry:
        doc["params"] = {**doc.get("params", {}), **entry["params"]}
    for key in ("x0", "mode", "follow"):
        if key in entry:
            doc[key] = copy.deepcopy(entry[key])
    if doc.get("mode", _scene_default("mode")) == "fixed":
        doc.pop("follow", None)
    settings = dict(doc.get("settings", {}))
    if entry["friction"] == "dry":
        doc["system"] = "stickslip_exact"
        settings["method"] = "exact"
    try:
        n_state = get_system(doc.get("system", _scene_default("system"))).dim
    except InputError as exc:
        raise InputError(f"{field}.scene", f"{path}: {exc}") from None
    needs, exponents = figure_needs(entry["figures"], n_state)
    if entry["figures"]:        # no figures: computed for a comparison, as the scene file says
        doc["needs"] = needs
        settings["stop_when_periodic"] = not exponents
        if exponents and not settings.get("target_stderr"):
            settings["target_stderr"] = target_default
        if not exponents:
            settings.pop("target_stderr", None)
    settings.update(entry.get("settings", {}))
    doc["settings"] = settings
    try:
        return Scene(doc, name=name)
    except InputError as exc:
        raise InputError(field, f"scene {path}: {exc}") from None


# --------------------------------------------------------------------------------- points

def point_args(name, point):
    """`stickslip point` arguments of a point of the points file: every parameter, the initial
    state, the settings and the exponents (default: all of the system's)."""
    try:
        system = get_system(point.get("system", _scene_default("system")))
        params = system.params(point["params"], field_prefix=f"{name}.params")
        x0 = initial_state(system, point["x0"], field=f"{name}.x0")
    except InputError as exc:
        raise InputError("points_file", str(exc)) from None
    args = [f"--system {system.name}"]
    args += [f"-p {k}={v!r}" for k, v in params.items()]
    args.append("--x0=" + ",".join(repr(float(v)) for v in x0))
    args.append(f"--exponents {int(point.get('exponents', system.dim))}")
    for k, v in point.get("settings", {}).items():
        args.append(f"--set {k}={str(v).lower() if isinstance(v, bool) else v}")
    return " ".join(args)


def load_points(config, scenes, root, validate=None):
    """The point figures the config names, from its points_file: {name: PointEntry}.
    ``validate(document)``: the points file's schema check (the workflow passes Snakemake's)."""
    if not config["points"]:
        return {}
    path = find_file(config["points_file"], root)
    try:
        points = yaml_load(path.read_text(), source=path, field="points_file")
    except OSError as exc:
        raise InputError("points_file", f"cannot read {str(path)!r}: {exc.strerror}", "a points file") from None
    except InputError as exc:
        if exc.field != "points_file":          # a duplicate key: the key is its field
            raise InputError("points_file", f"{path}: {exc}") from None
        raise
    if validate is not None:
        validate(points)
    for name in config["points"]:
        if name not in points:
            raise InputError("points", f"{name!r} is not in {path}", ", ".join(points))
        if name in scenes:
            raise InputError("points", f"{name!r} is also a scene name (both write results/{name}/)",
                             "names not in scenes")
    out, results = {}, config["results"].rstrip("/")
    for name in config["points"]:
        files = [f"{results}/{name}/point.json"] + [f"{results}/{name}/{fig}.{fmt}" for fig in POINT_FIGURES
                                                   for fmt in POINT_FORMATS]
        out[name] = PointEntry(point_args(name, points[name]), tuple(files))
    return out


# --------------------------------------------------------------------------------- the plan

class Plan:
    """What a config asks the workflow to do. ``scenes``: {name: Scene} in config order;
    ``chunks``: {key: ChunkEntry}, a key two scenes share once (computed once); ``scene_chunks``:
    {name: [key, ...]}; ``comparisons``, ``continuations``: the config's entries; ``points``:
    {name: PointEntry}. Paths are relative to the working directory."""

    def __init__(self, config, scenes, points):
        self.config = config
        self.results = config["results"].rstrip("/")
        self.logs = config["logs"].rstrip("/")
        self.ranks = int(config["mpi"]["ranks"])
        self.launcher = config["mpi"]["launcher"]
        self.formats = list(config["formats"])
        self.scenes = scenes
        self.comparisons = config["comparisons"]
        self.continuations = config["continuations"]
        self.points = points
        self.chunks, self.scene_chunks = {}, {}
        for name, scene in scenes.items():
            size = int(config["scenes"][name].get("chunk_size", config["chunk_size"]))
            n = max(1, math.ceil(scene.n_units / size))
            self.scene_chunks[name] = [scene.chunk_key(k, n) for k in range(n)]
            for k, key in enumerate(self.scene_chunks[name]):
                if key not in self.chunks:
                    start, stop = scene.chunk_bounds(k, n)
                    self.chunks[key] = ChunkEntry(key, name, k, n, start, stop, self.chunk_path(key))

    # -- chunks

    def chunk_path(self, key):
        return f"{self.results}/chunks/{key}.nc"

    def scene_chunk_paths(self, name):
        return [self.chunk_path(key) for key in self.scene_chunks[name]]

    def sweep_scene_text(self, key):
        """The scene a chunk is computed from: its producer's, without title and description (they
        do not change a chunk's content, so changing them must not recompute it)."""
        doc = {k: v for k, v in self.scenes[self.chunks[key].scene].document.items()
               if k not in ("title", "description")}
        return yaml.safe_dump(doc, sort_keys=False, default_flow_style=None, width=100)

    def sweep_chunk(self, key):
        c = self.chunks[key]
        return f"{c.k}/{c.n}"

    def sweep_about(self, key):
        c = self.chunks[key]
        unit = "lines" if self.scenes[c.scene].mode == "follow" else "points"
        return f"{c.scene} chunk {c.k + 1} of {c.n} ({c.unit_stop - c.unit_start} {unit})"

    def scene_about(self, name):
        return f"{self.scenes[name]!r}: {len(self.scene_chunks[name])} chunk(s)"

    def corrupt_chunks(self, log=None):
        """Keys of the chunk files present that fail their checksum (``atlas.verify_chunk``);
        read only: ``log`` is told what a run will do with each."""
        bad = {p for p, _ in atlas.quarantine_corrupt_chunks([c.path for c in self.chunks.values()], log=log,
                                                              dry_run=True)}
        return {key for key, c in self.chunks.items() if Path(c.path) in bad}

    # -- figures and targets

    def render_inputs(self, name, figure):
        out = {"atlas": f"{self.results}/{name}/atlas.nc"}
        other = self.config["scenes"][name].get("overlay")
        if other and figure in OVERLAID:
            out["overlay"] = f"{self.results}/{other}/atlas.nc"
        return out

    def render_options(self, name, figure):
        entry = self.config["scenes"][name]
        opts = [f"--formats {','.join(self.formats)}"]
        if figure in OVERLAID:
            opts.append(f"--coordinate {entry['coordinate']}")
            if entry.get("overlay"):
                opts.append(f"--overlay {self.results}/{entry['overlay']}/atlas.nc")
        return " ".join(opts)

    def scene_figures(self, name):
        return [f"{self.results}/{name}/figures/{fig}.{fmt}" for fig in self.config["scenes"][name]["figures"]
                for fmt in self.formats]

    def comparison_stem(self, name):
        return "eps_convergence" if self.comparisons[name].get("eps") else "disagreement"

    def comparison_outputs(self, name):
        stem = f"{self.results}/{name}/{self.comparison_stem(name)}"
        return [f"{stem}.{fmt}" for fmt in self.formats] + [f"{stem}.nc", f"{stem}.json"]

    def continuation_names(self, two_parameters):
        """Continuations with (True) or without (False) a second parameter."""
        return [n for n, c in self.continuations.items() if ("param2" in c) == two_parameters]

    def continuation_outputs(self, name):
        stem = f"{self.results}/{name}"
        out = [f"{stem}/branch.nc", f"{stem}/summary.json"] + [f"{stem}/branch.{fmt}" for fmt in self.formats]
        if "param2" in self.continuations[name]:
            out += [f"{stem}/curves.{fmt}" for fmt in self.formats]
        return out

    def continuation_inputs(self, name):
        c = self.continuations[name]
        out = {"atlas": f"{self.results}/{c['from']}/atlas.nc"}
        if "param2" in c:
            out["map"] = f"{self.results}/{c['param2']['map']}/atlas.nc"
        return out

    def continuation_options(self, name):
        c = self.continuations[name]
        (par, value), = c["at"].items()
        opts = [f"--at {par}={value}", f"--param {par}", f"--range {c['range'][0]},{c['range'][1]}",
                f"--max-points {c.get('max_points', 200)}"]
        if "branch" in c:
            opts.append(f"--branch {c['branch']}")
        if "param2" in c:
            p2 = c["param2"]
            opts += [f"--param2 {p2['name']}", f"--range2 {p2['range'][0]},{p2['range'][1]}",
                     f"--over-map {self.continuation_inputs(name)['map']}", f"--max-points2 {p2.get('max_points', 60)}"]
        return " ".join(opts)

    def targets(self):
        """Every file the workflow makes by default: each scene's figures and summary, each point's
        files, each comparison's and continuation's."""
        out = []
        for name in self.scenes:
            out += self.scene_figures(name)
            out.append(f"{self.results}/{name}/summary.txt")
        for point in self.points.values():
            out += point.outputs
        for name in self.comparisons:
            out += self.comparison_outputs(name)
        for name in self.continuations:
            out += self.continuation_outputs(name)
        return out

    def figure_files(self):
        """The figures a finished run lists: every scene figure and every point figure."""
        return [f for name in self.scenes for f in self.scene_figures(name)] + [
            f for point in self.points.values() for f in point.outputs if not f.endswith(".json")]


def _check_names(config, scenes):
    """The config's cross references: overlays, comparisons and continuations name scenes, and
    names that would share results/NAME/ are refused."""
    for name, entry in config["scenes"].items():
        other = entry.get("overlay")
        if other is not None:
            if other not in scenes or other == name:
                raise InputError(f"scenes.{name}.overlay", f"unknown scene {other!r}",
                                 ", ".join(n for n in scenes if n != name))
            if not set(OVERLAID) & set(entry["figures"]):
                raise InputError(f"scenes.{name}.overlay", "is drawn on the bifurcation diagram or above the "
                                 "basin fractions only", "figures with bifurcation or basin_fractions")
    for name, cmp in config["comparisons"].items():
        for side in ("a", "b"):
            if cmp[side] not in scenes:
                raise InputError(f"comparisons.{name}.{side}", f"unknown scene {cmp[side]!r}", ", ".join(scenes))
        if name in scenes:
            raise InputError(f"comparisons.{name}", "is also a scene name (both write results/NAME/)",
                             "names not in scenes")
    for name, c in config["continuations"].items():
        if c["from"] not in scenes:
            raise InputError(f"continuations.{name}.from", f"unknown scene {c['from']!r}", ", ".join(scenes))
        if "param2" in c and c["param2"]["map"] not in scenes:
            raise InputError(f"continuations.{name}.param2.map", f"unknown scene {c['param2']['map']!r}",
                             ", ".join(scenes))
        if name in scenes or name in config["comparisons"]:
            raise InputError(f"continuations.{name}", "is also a scene or comparison name (all write "
                             "results/NAME/)", "names not in scenes or comparisons")


def build(config, root, validate_points=None):
    """The plan of a validated workflow config. ``root``: the workflow's directory (the config
    schema, and where relative scene and points files are looked for after the working
    directory); ``validate_points(document)``: the points file's schema check, if any."""
    config = with_defaults(config, root)
    scenes = {name: resolve_scene(name, entry, config["target_stderr"], root)
              for name, entry in config["scenes"].items()}
    _check_names(config, scenes)
    return Plan(config, scenes, load_points(config, scenes, root, validate_points))
