"""Scenes: the YAML files users write, validated once, and the grid of points they define.

A scene names a system, its fixed parameters and initial condition, the swept parameters
(the grid axes), how each point starts (mode ``fixed``: from x0; mode ``follow``: continuation
along one axis, from the final state of the previous point, up, down or both), what to compute
(``needs``) and the numerical settings. The format is the JSON Schema
``stickslip_core/schemas/scene.schema.yaml`` (its descriptions document every field); checks
that need the system (names, ranges) follow it here. Every error is an ``InputError`` naming
the field and what is allowed, raised before any work starts.

Work is divided into *units*: a single point in mode fixed, a whole continuation line in mode
follow (its points depend on each other). ``Scene.chunk(k, n)`` is the k-th of n contiguous
slices of the units in C order over the unit grid, ``Scene.chunk_key(k, n)`` a content hash
of exactly what determines a chunk's results (system, every point's full parameter vector, the
start state, the line structure, the settings, what is stored), so that chunks two scenes
share can be computed once.
"""
import copy
import hashlib
import json
import re
from dataclasses import dataclass, replace
from functools import lru_cache
from importlib import resources
from pathlib import Path

import numpy as np
import yaml

from . import __version__
from .cost import estimate
from .errors import InputError
from .formatting import format_bytes, format_seconds
from .orbit import resolve_method
from .sections import Section
from .settings import Settings
from .systems import get_system

NEEDS = ("poincare", "lambda_max", "spectrum", "stick_fraction", "regime")
DIRECTIONS = ("up", "down")
CHUNK_FORMAT = "stickslip-chunk-1"
# Grids beyond these sizes are refused with an estimate of what they would cost (cost.estimate):
# past 1e9 points the merge's grid index alone takes 4 GB and even 1 ms a point is 11 CPU-days; an
# axis of more than 1e7 values is larger than any figure can show.
MAX_AXIS_POINTS = 10 ** 7
MAX_GRID_POINTS = 10 ** 9
# A scene whose lower bound of CPU time (cost.estimate: steps no longer than h_max at 1 us) passes
# 1e9 s (30 CPU-years; really 5-20x more) is refused as a mistake.
MAX_CPU_SECONDS = 1e9


# --------------------------------------------------------------------------- YAML and schema

class _Loader(yaml.SafeLoader):
    """Safe YAML loader that reads ``1e-8`` as a float (YAML 1.1 needs a dot) and refuses
    duplicate keys (PyYAML keeps the last silently)."""


_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"""^(?:[-+]?(?:[0-9][0-9_]*)\.[0-9_]*(?:[eE][-+]?[0-9]+)?
                    |[-+]?(?:[0-9][0-9_]*)(?:[eE][-+]?[0-9]+)
                    |\.[0-9_]+(?:[eE][-+]?[0-9]+)?
                    |[-+]?\.(?:inf|Inf|INF)
                    |\.(?:nan|NaN|NAN))$""", re.X),
    list("-+0123456789."))


def _construct_mapping(loader, node, deep=False):
    seen = set()
    for key_node, _ in node.value:
        key = loader.construct_object(key_node, deep=deep)
        if not isinstance(key, (str, int, float, bool, type(None))):      # {{}}: a mapping as a key
            raise yaml.constructor.ConstructorError(None, None, f"a {type(key).__name__} as a key",
                                                    key_node.start_mark)
        if key in seen:
            raise InputError(str(key), f"duplicate key ({_where(key_node.start_mark)})", "each key once")
        seen.add(key)
    return yaml.SafeLoader.construct_mapping(loader, node, deep)


_Loader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _construct_mapping)


MAX_YAML_NODES = 10 ** 6


def _expanded_size(obj, memo, limit):
    """Number of nodes of ``obj`` with YAML aliases expanded (what a validator walks), counted
    once per distinct node; stops counting past ``limit``."""
    if id(obj) in memo:
        return memo[id(obj)]
    size = 1
    if isinstance(obj, dict):
        items = list(obj.keys()) + list(obj.values())
    elif isinstance(obj, list):
        items = obj
    else:
        items = ()
    for item in items:
        size += _expanded_size(item, memo, limit)
        if size > limit:
            break
    memo[id(obj)] = size
    return size


_TEXT = "<text>"          # the name of YAML text that comes from no file


def _where(mark):
    """Where a YAML mark points: the file (when the text came from one), line and column, from 1."""
    place = f"line {mark.line + 1}, column {mark.column + 1}"
    return place if mark.name in (_TEXT, "<unicode string>") else f"{mark.name}, {place}"


def _yaml_error_text(exc):
    """A YAML syntax error in one line: where (file, line, column) and what was expected there."""
    if isinstance(exc, yaml.MarkedYAMLError) and exc.problem_mark is not None:
        text = f"{_where(exc.problem_mark)}: {exc.problem}"
        if exc.context:
            text += f" ({exc.context}" + (f" at line {exc.context_mark.line + 1}" if exc.context_mark else "") + ")"
    else:
        text = str(exc)
    return " ".join(text.split())


def yaml_load(text, source=None, field="scene"):
    """Parse YAML text with the scene loader (floats like 1e-8, no duplicate keys). Refuses,
    as ``InputError`` of ``field``, text that is not YAML (naming ``source``, the file it was
    read from, and the line), nests deeper than Python can follow, or whose aliases expand to
    more than ``MAX_YAML_NODES`` nodes (a "billion laughs" document)."""
    where = f"{source}: " if source is not None else ""
    loader = None
    try:
        loader = _Loader(text)          # refuses unprintable characters already
        loader.name = str(source) if source is not None else _TEXT
        doc = loader.get_single_data()
    except yaml.YAMLError as exc:
        raise InputError(field, f"not valid YAML: {where if loader is None else ''}{_yaml_error_text(exc)}",
                         "a YAML mapping") from None
    except RecursionError:
        raise InputError(field, f"{where}nested too deeply", "a YAML mapping of scene fields") from None
    finally:
        if loader is not None:
            loader.dispose()
    try:
        size = _expanded_size(doc, {}, MAX_YAML_NODES)
    except RecursionError:
        raise InputError(field, f"{where}nested too deeply", "a YAML mapping of scene fields") from None
    if size > MAX_YAML_NODES:
        raise InputError(field, f"{where}expands to more than {MAX_YAML_NODES} values (through aliases)",
                         "a YAML mapping of scene fields")
    return doc


@lru_cache(maxsize=1)
def schema():
    """The scene JSON Schema (a dict), from the package data."""
    text = resources.files("stickslip_core").joinpath("schemas/scene.schema.yaml").read_text()
    return yaml_load(text)


def _field(path):
    out = ""
    for p in path:
        out += f"[{p}]" if isinstance(p, int) else (f".{p}" if out else str(p))
    return out or "scene"


def _describe(v):
    return json.dumps(v) if isinstance(v, (list, dict, str)) else repr(v)


def _schema_error(err):
    """An ``InputError`` from the first (shallowest) jsonschema error: field, problem, allowed
    (from the schema where the error itself names nothing allowed)."""
    exc = _schema_error_text(err)
    if exc.allowed:
        return exc
    sch = err.schema if isinstance(err.schema, dict) else {}
    t = sch.get("type")
    allowed = (sch.get("x-allowed") or (", ".join(map(str, sch["enum"])) if "enum" in sch else None)
               or (f"{'an' if t[0] in 'aeiou' else 'a'} {t}" if isinstance(t, str) else None)
               or " ".join(str(sch.get("description", "see stickslip_core/schemas/scene.schema.yaml")).split()))
    return InputError(exc.field, exc.problem, allowed)


def _schema_error_text(err):
    field = _field(err.absolute_path)
    sch = err.schema if isinstance(err.schema, dict) else {}
    v, inst = err.validator, err.instance
    allowed = sch.get("x-allowed")
    if v == "additionalProperties":
        props = list(sch.get("properties", {}))
        extra = [k for k in inst if k not in props]
        if props:
            return InputError(_field(list(err.absolute_path) + [extra[0]]), "unknown field", ", ".join(props))
        return InputError(field, err.message, allowed)
    if v == "required":
        missing = [k for k in err.validator_value if k not in inst]
        sub = sch.get("properties", {}).get(missing[0], {})
        if "$ref" in sub:
            sub = schema()["$defs"].get(sub["$ref"].rsplit("/", 1)[-1], {})
        what = sub.get("x-allowed") or (f"{'an' if sub['type'][0] in 'aeiou' else 'a'} {sub['type']}"
                                        if isinstance(sub.get("type"), str) else None)
        if missing[0] == "sweep":
            what = "a list of {param: NAME, linspace|logspace: [start, stop, num] or values: [...]}"
        return InputError(_field(list(err.absolute_path) + [missing[0]]), "missing required field", what)
    if v == "enum":
        return InputError(field, f"unknown value {_describe(inst)}", ", ".join(map(str, err.validator_value)))
    if v in ("oneOf", "anyOf", "not"):
        problem = sch.get("x-problem") or f"invalid value {_describe(inst)}"
        return InputError(field, problem, allowed)
    if v == "type":
        t = err.validator_value
        return InputError(field, f"must be {'an' if t[0] in 'aeiou' else 'a'} {t}, got {_describe(inst)}", allowed)
    bounds = {"minimum": ">=", "maximum": "<=", "exclusiveMinimum": ">", "exclusiveMaximum": "<"}
    if v in bounds:
        return InputError(field, f"must be {bounds[v]} {err.validator_value}, got {_describe(inst)}",
                          allowed or f"{bounds[v]} {err.validator_value}")
    if v in ("minItems", "maxItems"):
        word = "at least" if v == "minItems" else "at most"
        return InputError(field, f"needs {word} {err.validator_value} item(s), got {len(inst)}", allowed)
    if v == "pattern":
        return InputError(field, f"invalid value {_describe(inst)}", allowed or err.validator_value)
    return InputError(field, err.message, allowed)


def fill_defaults(doc, sch, defs=None):
    """Fill the schema's ``default`` values into ``doc`` (objects only, recursively). With
    ``defs`` (a schema's ``$defs``), local ``#/$defs/NAME`` references are followed too, also
    as the ``additionalProperties`` of a mapping; other references are left alone."""
    def local(sub):
        ref = sub.get("$ref", "") if defs is not None and isinstance(sub, dict) else ""
        return defs[ref.split("/")[-1]] if ref.startswith("#/$defs/") else sub

    for key, sub in sch.get("properties", {}).items():
        sub = local(sub)
        if key not in doc and "default" in sub:
            doc[key] = copy.deepcopy(sub["default"])
        if isinstance(doc.get(key), dict) and sub.get("type") == "object":
            fill_defaults(doc[key], sub, defs)
            extra = sub.get("additionalProperties")
            if isinstance(extra, dict) and local(extra) is not extra:
                for item in doc[key].values():
                    if isinstance(item, dict):
                        fill_defaults(item, local(extra), defs)


def validate_document(doc):
    """Validate a parsed scene against the schema; raises ``InputError`` on the first error."""
    import jsonschema
    if not isinstance(doc, dict):
        raise InputError("scene", f"must be a mapping, got {type(doc).__name__}", "a YAML mapping of scene fields")
    validator = jsonschema.Draft202012Validator(schema())
    errors = sorted(validator.iter_errors(doc), key=lambda e: (len(e.absolute_path), [str(p) for p in e.absolute_path]))
    if errors:
        raise _schema_error(errors[0])


# --------------------------------------------------------------------------- the scene

@dataclass(frozen=True)
class Axis:
    name: str
    values: np.ndarray      # float64, strictly increasing
    spec: dict              # the normalized sweep entry, e.g. {"param": "xi2", "linspace": [0.1, 2.1, 201]}
    kind: str = "param"     # "param": a parameter; "state": a component of the initial state

    def __len__(self):
        return len(self.values)


@dataclass(frozen=True)
class Needs:
    poincare: bool
    lambda_max: bool
    spectrum: int           # number of exponents stored as `spectrum` (0: none)
    stick_fraction: bool
    regime: bool

    @property
    def exponents(self):
        """Tangent vectors to integrate: M for a spectrum, else 1 for lambda_max or regime."""
        return max(self.spectrum, 1 if (self.lambda_max or self.regime) else 0)

    def to_list(self):
        out = [n for n in ("poincare", "lambda_max", "stick_fraction", "regime") if getattr(self, n)]
        if self.spectrum:
            out.append({"spectrum": self.spectrum})
        return out


@dataclass(frozen=True)
class Point:
    index: tuple            # index into the atlas grid (branch first in mode follow)
    params: dict            # the full parameter dict of the system
    branch: str             # "up" / "down" in mode follow, "" in mode fixed
    x0: tuple = None        # the initial state where states are swept (None: the scene's x0)


@dataclass(frozen=True)
class Unit:
    """The smallest piece of work: one point (mode fixed) or one continuation line, its points in
    the order they are computed (each starts from the previous one's final state)."""
    index: int
    points: tuple


@dataclass(frozen=True)
class Chunk:
    k: int
    n: int
    unit_start: int
    unit_stop: int
    units: tuple

    @property
    def points(self):
        return tuple(p for u in self.units for p in u.points)

    @property
    def n_points(self):
        return sum(len(u.points) for u in self.units)


def initial_state(system, x0, field="x0"):
    """The initial state of ``system`` from ``x0`` as a scene or point gives it: a list of every
    state in order, a mapping STATE: value (states not named are 0), or None (the system's)."""
    if isinstance(x0, dict):
        for k in x0:
            if k not in system.state_names:
                raise InputError(f"{field}.{k}", f"unknown state of system {system.name!r}",
                                 ", ".join(system.state_names))
        x0 = [x0.get(k, 0.0) for k in system.state_names]
    return system.initial_state(x0, field_name=field)


class Scene:
    """A validated scene. Build with ``load_scene(path)`` or ``Scene.from_text(yaml_text)``.

    Attributes: ``name``, ``title``, ``system`` (``systems.System``), ``params`` (the full fixed
    parameter dict; swept ones hold their default), ``fixed`` (the non-swept parameters),
    ``x0``, ``axes`` (tuple of ``Axis``), ``mode``, ``follow_axis``, ``directions``, ``needs``
    (``Needs``), ``settings`` (``Settings``), ``document`` (the normalized scene, defaults filled).
    """

    def __init__(self, doc, name=None):
        doc = copy.deepcopy(doc)
        validate_document(doc)
        fill_defaults(doc, schema())
        if "name" not in doc:
            doc["name"] = name or "scene"
        self.name = doc["name"]
        self.title = doc.get("title", self.name)
        self.system = get_system(doc["system"])
        sysm = self.system

        names = [a.get("param", a.get("state")) for a in doc["sweep"]]
        for i, a in enumerate(doc["sweep"]):
            if "param" in a and "state" in a:
                raise InputError(f"sweep[{i}]", "names both a param and a state", "one of param, state")
            if "state" in a:
                if a["state"] not in sysm.state_names:
                    raise InputError(f"sweep[{i}].state", f"unknown state {a['state']!r} of system {sysm.name!r}",
                                     ", ".join(sysm.state_names))
            elif a["param"] not in sysm.param_names:
                raise InputError(f"sweep[{i}].param", f"unknown parameter {a['param']!r} of system {sysm.name!r}",
                                 ", ".join(sysm.param_names))
            kind = "state" if "state" in a else "param"
            if names.index(names[i]) != i:
                raise InputError(f"sweep[{i}].{kind}", f"{names[i]!r} is swept twice", f"each {kind} once")
            if kind == "param" and a["param"] in doc["params"]:
                raise InputError(f"params.{a['param']}", "is also swept; a swept parameter is not fixed",
                                 "parameters not in sweep")
        self.params = sysm.params(doc["params"], field_prefix="params")
        self.fixed = {k: v for k, v in self.params.items() if k not in names}
        self.axes = tuple(self._axis(i, a) for i, a in enumerate(doc["sweep"]))
        self.x0 = initial_state(self.system, doc.get("x0"))
        doc["x0"] = [float(v) for v in self.x0]

        self.mode = doc["mode"]
        if self.mode == "follow":
            fol = doc.setdefault("follow", {})
            fol.setdefault("axis", names[0])
            fol.setdefault("direction", "up")
            if fol["axis"] not in names:
                raise InputError("follow.axis", f"{fol['axis']!r} is not swept", ", ".join(names))
            self.follow_axis = fol["axis"]
            self.directions = DIRECTIONS if fol["direction"] == "both" else (fol["direction"],)
            states = [a.name for a in self.axes if a.kind == "state"]
            if states:
                raise InputError("sweep", f"initial states {states} are swept in mode follow, where each point "
                                 "starts from the previous one's final state", "mode: fixed to sweep initial states")
        else:
            if "follow" in doc:
                raise InputError("follow", "only with mode: follow", "mode: follow, or no follow section")
            self.follow_axis = None
            self.directions = ()

        self.needs = self._needs(doc["needs"])
        doc["needs"] = self.needs.to_list()
        self.settings = self._settings(doc["settings"])
        doc["settings"] = self.settings.to_dict()
        del doc["settings"]["exponents"]
        self.document = doc
        self._check_size()

    def _check_size(self):
        """Refuse a grid too large to be meant, with what it would cost (``cost.estimate``)."""
        n = 1
        for a in self.axes:
            n *= len(a)
        est = estimate(self)
        grid = " x ".join(f"{a.name} {len(a)}" for a in self.axes)
        cost = (f"its atlas would take at least {format_bytes(est['atlas_bytes'])} and computing it at least "
                f"{format_seconds(est['cpu_s_min'])}")
        if n > MAX_GRID_POINTS:
            raise InputError("sweep", f"the grid has {n:.3g} points ({grid}): {cost}",
                             f"at most {MAX_GRID_POINTS:.0e} points")
        if est["cpu_s_min"] > MAX_CPU_SECONDS:
            st = self.settings
            raise InputError("settings", f"{n} points ({grid}) of transient {st.transient:g} + time {st.time:g} at "
                             f"steps <= h_max {st.h_max:g}: {cost}",
                             f"a scene below {MAX_CPU_SECONDS:.0e} CPU-seconds at 1 us a step "
                             "(fewer points, shorter times, or a larger h_max)")

    # -- construction helpers

    @classmethod
    def from_text(cls, text, name=None, source=None):
        """A scene from YAML text; ``source``: the file it was read from, named in YAML errors."""
        return cls(yaml_load(text, source), name=name)

    def _axis(self, i, a):
        field = f"sweep[{i}]"
        kind = "state" if "state" in a else "param"
        name = a[kind]
        for key in ("linspace", "logspace"):
            if key in a and a[key][2] > MAX_AXIS_POINTS:
                raise InputError(f"{field}.{key}", f"{a[key][2]:.3g} points on one axis are refused (an axis "
                                 f"takes 8 bytes a value in every chunk and the atlas, and each value is at least "
                                 f"one point to compute)", f"num <= {MAX_AXIS_POINTS:.0e}")
        if "linspace" in a:
            start, stop, num = a["linspace"]
            if num > 1 and not start < stop:
                raise InputError(f"{field}.linspace", f"start must be < stop, got {start} >= {stop} (the grid is "
                                 "stored ascending; sweep downward with mode: follow, direction: down)",
                                 "[start, stop, num] with start < stop")
            with np.errstate(over="ignore", invalid="ignore"):      # checked for finiteness below
                values = np.linspace(float(start), float(stop), int(num))
            spec = {kind: name, "linspace": [float(start), float(stop), int(num)]}
        elif "logspace" in a:
            start, stop, num = a["logspace"]
            if num > 1 and not start < stop:
                raise InputError(f"{field}.logspace", f"start must be < stop, got {start} >= {stop}",
                                 "[start, stop, num] with 0 < start < stop")
            with np.errstate(over="ignore", invalid="ignore"):
                values = np.geomspace(float(start), float(stop), int(num))
            spec = {kind: name, "logspace": [float(start), float(stop), int(num)]}
        else:
            values = np.array([float(v) for v in a["values"]])
            if not np.all(np.isfinite(values)):
                raise InputError(f"{field}.values", "must be finite", "finite numbers")
            if np.any(np.diff(values) <= 0):
                raise InputError(f"{field}.values", "must be strictly increasing (sweep downward with mode: follow, "
                                 "direction: down)", "strictly increasing numbers")
            spec = {kind: name, "values": [float(v) for v in values]}
        key = next(k for k in ("linspace", "logspace", "values") if k in a)
        if not np.all(np.isfinite(values)):
            raise InputError(f"{field}.{key}", "gives non-finite values", "finite numbers")
        if np.any(np.diff(values) <= 0):       # e.g. a linspace finer than float64 resolves
            raise InputError(f"{field}.{key}", "gives repeated values (the interval is too narrow for the number "
                             "of points in float64)", "values that differ")
        # the parameter constraints are bounds (finite, > 0, >= 0): the ends of an ascending axis decide
        for v in (values[:1] if len(values) < 2 or kind == "state" else values[[0, -1]]):
            if kind == "state":
                break
            try:
                self.system.params({**self.params, name: v})
            except InputError as exc:
                raise InputError(f"{field}.{key}", f"{name}={v:g}: {exc.problem}", exc.allowed) from None
        values.setflags(write=False)
        return Axis(name, values, spec, kind)

    def _needs(self, items):
        seen = {}
        for i, item in enumerate(items):
            key = item if isinstance(item, str) else "spectrum"
            if key in seen:
                raise InputError(f"needs[{i}]", f"{key} is listed twice", "each need once")
            seen[key] = item
        spectrum = 0
        if "spectrum" in seen:
            item = seen["spectrum"]
            spectrum = self.system.dim if isinstance(item, str) else int(item["spectrum"])
            if spectrum > self.system.dim:
                raise InputError("needs.spectrum", f"at most {self.system.dim} exponents for system "
                                 f"{self.system.name!r}, got {spectrum}", f"1..{self.system.dim}")
        return Needs(poincare="poincare" in seen, lambda_max="lambda_max" in seen, spectrum=spectrum,
                     stick_fraction="stick_fraction" in seen, regime="regime" in seen)

    def _settings(self, d):
        settings = Settings.from_dict(d, field_prefix="settings")
        # the section resolved here, so the normalized scene does not depend on a system default
        section = settings.section or self.system.default_section
        settings = replace(settings, exponents=self.needs.exponents, section=section).validated()
        Section.parse(settings.section, self.system.state_names, "settings.section")
        if settings.stop_when_periodic and settings.exponents:
            raise InputError("settings.stop_when_periodic", "needs no tangent vectors: it has no effect while "
                             "lambda_max, spectrum or regime are needed", "needs from poincare, stick_fraction")
        if settings.target_stderr > 0 and not settings.exponents:
            raise InputError("settings.target_stderr", "needs exponents (lambda_max, spectrum or regime)",
                             "0 when no exponents are needed")
        resolve_method(self.system, self.params, settings)     # method known and fit for the system
        return settings

    # -- the grid

    @property
    def dims(self):
        """Atlas grid dimensions: ``branch`` first in mode follow, then the swept axes."""
        return (("branch",) if self.mode == "follow" else ()) + tuple(a.name for a in self.axes)

    @property
    def shape(self):
        return ((len(self.directions),) if self.mode == "follow" else ()) + tuple(len(a) for a in self.axes)

    @property
    def coords(self):
        out = {}
        if self.mode == "follow":
            out["branch"] = np.array(self.directions)
        for a in self.axes:
            out[a.name] = a.values
        return out

    @property
    def n_points(self):
        return int(np.prod(self.shape))

    @property
    def follow_position(self):
        """Position of the follow axis in ``dims`` (None in mode fixed)."""
        return self.dims.index(self.follow_axis) if self.follow_axis else None

    @property
    def unit_shape(self):
        """Shape of the grid of units: all grid dims but the follow axis (mode follow)."""
        s = list(self.shape)
        if self.mode == "follow":
            del s[self.follow_position]
        return tuple(s)

    @property
    def n_units(self):
        return int(np.prod(self.unit_shape))

    def unit(self, u):
        """Unit number ``u`` (C order over ``unit_shape``)."""
        idx = tuple(int(i) for i in np.unravel_index(u, self.unit_shape)) if self.unit_shape else ()
        if self.mode == "fixed":
            return Unit(u, (self._point(idx, ""),))
        fp = self.follow_position
        branch = self.directions[idx[0]]
        n = self.shape[fp]
        order = range(n) if branch == "up" else range(n - 1, -1, -1)
        return Unit(u, tuple(self._point(idx[:fp] + (j,) + idx[fp:], branch) for j in order))

    def _point(self, index, branch):
        off = 1 if self.mode == "follow" else 0
        params = dict(self.params)
        x0 = None
        for a, i in zip(self.axes, index[off:]):
            if a.kind == "state":
                x0 = list(self.x0) if x0 is None else x0
                x0[self.system.state_names.index(a.name)] = float(a.values[i])
            else:
                params[a.name] = float(a.values[i])
        return Point(tuple(index), params, branch, None if x0 is None else tuple(x0))

    def units(self):
        for u in range(self.n_units):
            yield self.unit(u)

    def points(self):
        """Every grid point once, in the order of the units (and of continuation in a line)."""
        for unit in self.units():
            yield from unit.points

    def chunk_bounds(self, k, n):
        """Units [start, stop) of chunk k of n: contiguous, sizes differing by at most one."""
        if not (isinstance(n, int) and n >= 1):
            raise InputError("--chunk", f"N must be an integer >= 1, got {n!r}", "K/N with 0 <= K < N")
        if not (isinstance(k, int) and 0 <= k < n):
            raise InputError("--chunk", f"K must be in 0..{n - 1}, got {k!r}", "K/N with 0 <= K < N")
        U = self.n_units
        return k * U // n, (k + 1) * U // n

    def chunk(self, k, n):
        start, stop = self.chunk_bounds(k, n)
        return Chunk(k, n, start, stop, tuple(self.unit(u) for u in range(start, stop)))

    def chunk_key(self, k, n):
        """Content hash (20 hex digits) of what determines chunk k of n's results."""
        return content_key(self, self.chunk(k, n))

    # -- output

    def to_yaml(self):
        """The normalized scene (defaults filled in) as YAML; ``Scene.from_text`` reads it back."""
        return yaml.safe_dump(self.document, sort_keys=False, default_flow_style=None, width=100)

    def __repr__(self):
        return (f"Scene({self.name!r}, system={self.system.name}, mode={self.mode}, "
                f"grid={dict(zip(self.dims, self.shape))})")


def content_key(scene, chunk):
    """SHA-256 (first 20 hex digits) of the chunk's content: format and package version, system
    (and a plugin's fingerprint), settings, needs, x0, and for every unit its points' full parameter vectors in computing order
    (and their initial states, where the scene sweeps states)."""
    h = hashlib.sha256()
    h.update(json.dumps({"format": CHUNK_FORMAT, "version": __version__, "system": scene.system.name,
                         "settings": scene.settings.to_dict(), "needs": scene.needs.to_list(),
                         "state_names": list(scene.system.state_names)}, sort_keys=True).encode())
    if scene.system.fingerprint:        # a plugin's equations (built-in systems: the version says them)
        h.update(scene.system.fingerprint.encode())
    h.update(np.ascontiguousarray(scene.x0, dtype="<f8").tobytes())
    for unit in chunk.units:
        h.update(np.int64(len(unit.points)).tobytes())
        h.update(np.array([scene.system.param_vector(p.params) for p in unit.points], dtype="<f8").tobytes())
        if any(p.x0 is not None for p in unit.points):      # swept initial states (scenes without: keys unchanged)
            h.update(np.array([p.x0 if p.x0 is not None else scene.x0 for p in unit.points], dtype="<f8").tobytes())
    return h.hexdigest()[:20]


def load_scene(path):
    """Read and validate a scene file; the name defaults to the file's stem. A bare name that is
    no file (no directory, no suffix), e.g. ``tiny_map``, names a scene shipped with the package
    (``packaged_scenes()``), so that the README's examples run from any directory."""
    path = Path(path)
    if not path.exists() and path.parent == Path(".") and not path.suffix:
        if str(path) not in packaged_scenes():
            raise InputError("scene", f"no file {str(path)!r} and no packaged scene of that name",
                             "a YAML scene file, or a packaged scene: " + ", ".join(packaged_scenes()))
        path = example_scene_path(str(path))
    try:
        text = path.read_text()
    except OSError as exc:
        raise InputError("scene", f"cannot read {str(path)!r}: {exc.strerror}", "a readable YAML file") from None
    except UnicodeDecodeError:
        raise InputError("scene", f"{str(path)!r} is not a text file (not UTF-8)", "a YAML scene file") from None
    return Scene.from_text(text, name=path.stem.removesuffix(".scene"), source=path)


def packaged_scenes():
    """Names of the example scenes shipped with the package (``stickslip_core/scenes/NAME.yaml``)."""
    return tuple(sorted(f.name[:-5] for f in resources.files("stickslip_core").joinpath("scenes").iterdir()
                        if f.name.endswith(".yaml")))


def example_scene_path(name="tiny_map"):
    """Path of an example scene shipped with the package (``stickslip_core/scenes/NAME.yaml``)."""
    return Path(str(resources.files("stickslip_core").joinpath(f"scenes/{name}.yaml")))
