"""``stickslip systems [NAME]``: the systems (built-in and plugins), and one system's description."""
import json
import textwrap

from ..errors import InputError


def add_parser(sub):
    p = sub.add_parser("systems", help="the systems (built-in and plugins), or one system's parameters and equations",
                       description="Without NAME: every system the registry knows, built-in and installed plugins "
                                   "(entry point group stickslip.systems). With NAME (a name, or a plugin's "
                                   "package.module:ATTRIBUTE): its states, parameters with defaults and ranges, "
                                   "initial state, default section, friction contacts, equations and reference. "
                                   "docs/systems.md says how to add a system.")
    p.add_argument("name", nargs="?", metavar="NAME", help="a system to describe")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    return p


def describe(system):
    """One system as a dict (what ``stickslip systems NAME --json`` prints)."""
    return {"name": system.name, "summary": system.summary, "kind": "plugin" if system.plugin else "built-in",
            "states": list(system.state_names),
            "params": [{"name": n, "default": v, "range": system.range_text(n)} for n, v in system.defaults.items()],
            "x0": list(system.default_x0), "section": system.default_section, "contacts": system.n_contacts,
            "exact": system.exact, "equations": system.equations, "reference": system.reference,
            **({"fingerprint": system.fingerprint} if system.plugin else {})}


def _listing(as_json):
    from ..systems import REGISTRY, get_system, plugins
    rows = [(name, "built-in", s.dim, s.summary) for name, s in REGISTRY.items()]
    for name, ep in sorted(plugins.entry_points().items()):
        if name in REGISTRY:
            rows.append((name, f"plugin {ep.value}", "", "shadowed by the built-in system of that name"))
            continue
        try:
            s = get_system(name)
            rows.append((name, f"plugin {ep.value}", s.dim, s.summary))
        except InputError as exc:
            rows.append((name, f"plugin {ep.value}", "", f"does not load: {exc}"))
    if as_json:
        print(json.dumps([dict(zip(("name", "kind", "dim", "summary"), r)) for r in rows], indent=1))
        return 0
    width = max(len(r[0]) for r in rows)
    kind = max(len(r[1]) for r in rows)
    for r in rows:
        print(f"{r[0]:<{width}}  {r[1]:<{kind}}  {str(r[2]):>2}  {r[3]}")
    print("\nstickslip systems NAME: one system's parameters, states, section and equations; a plugin's "
          "package.module:ATTRIBUTE works as NAME everywhere (docs/systems.md)")
    return 0


def run(args):
    if args.name is None:
        return _listing(args.json)
    from ..systems import get_system
    system = get_system(args.name)
    d = describe(system)
    if args.json:
        print(json.dumps(d, indent=1))
        return 0
    lines = [f"{d['name']} ({d['kind']}): {d['summary']}", "",
             f"states: {' '.join(d['states'])}", "parameters (default, allowed):"]
    width = max(len(p["name"]) for p in d["params"]) if d["params"] else 0
    lines += [f"  {p['name']:<{width}}  {p['default']:<12.12g}  {p['range']}" for p in d["params"]]
    lines += [f"initial state (x0): {','.join(f'{v:.12g}' for v in d['x0'])}",
              f"default section: {d['section']}",
              f"friction contacts: {d['contacts']}" + (" (event-driven exact model)" if d["exact"] else ""),
              "", "equations:"]
    lines += ["  " + line for line in d["equations"].splitlines()]
    lines += ["", "reference:"] + textwrap.wrap(" ".join(d["reference"].split()), 96, initial_indent="  ",
                                                subsequent_indent="  ")
    if system.plugin:
        lines.append(f"fingerprint of the equations: {d['fingerprint']}")
    print("\n".join(lines))
    return 0
