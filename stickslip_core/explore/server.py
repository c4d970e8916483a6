"""The explorer's local HTTP server: the page, the atlases' maps and cells, recomputation and box
scenes, for one user on this machine.

A local server that computes and writes files is a door into the machine: any web page the user
opens can send requests to 127.0.0.1, and DNS rebinding can make a foreign name resolve there.
So (as Jupyter's server does): it binds to the loopback address only; every request carries a
random token (``?token=`` or the ``X-Stickslip-Token`` header), compared in constant time; the
Host header must name the loopback address and this port (a rebinding name does not); an Origin
header, where there is one, must be this server's; a POST must be JSON (which a foreign page
cannot send without a preflight this server never answers). The page names atlases and jobs by
keys the server made; scene files are written only under the directory chosen at start, under
names the server makes; no request runs code or a command of the client's choosing.
"""
import base64
import hmac
import json
import logging
import secrets
import threading
from http import HTTPStatus
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from importlib import resources
from pathlib import Path
from urllib.parse import parse_qs, urlsplit

import numpy as np

from .. import __version__
from ..errors import InputError
from .jobs import FIGURE_NAMES, Jobs, recompute_cell, sweep_box
from .views import AtlasView, continuation_curves, curves_for, difference

log = logging.getLogger(__name__)
LOOPBACK = "127.0.0.1"
TOKEN_HEADER = "X-Stickslip-Token"
MAX_BODY = 64 * 1024
STATIC = {"/": ("index.html", "text/html; charset=utf-8"),
          "/static/explore.js": ("explore.js", "text/javascript; charset=utf-8"),
          "/static/explore.css": ("explore.css", "text/css; charset=utf-8")}
SECURITY_HEADERS = {
    "Content-Security-Policy": "default-src 'none'; script-src 'self'; style-src 'self'; img-src 'self' data:; "
                               "connect-src 'self'; base-uri 'none'; form-action 'none'; frame-ancestors 'none'",
    "X-Content-Type-Options": "nosniff", "Referrer-Policy": "no-referrer", "Cache-Control": "no-store",
    "Cross-Origin-Resource-Policy": "same-origin",
}


class Refused(Exception):
    """A request that fails a security check: answered 403 (or 404), nothing done."""

    def __init__(self, status, reason):
        super().__init__(reason)
        self.status = status


def _b64(a):
    return base64.b64encode(np.ascontiguousarray(a, dtype="<f4").tobytes()).decode("ascii")


class Explorer:
    """The server's state: the atlases, the jobs, the token and the scene directory."""

    def __init__(self, atlases, scenes_dir, workers=1, port=0, token=None, verbose=False, branches=()):
        self.verbose = verbose          # log every request (else refusals and errors only)
        self.views = {}
        for i, path in enumerate(atlases):
            v = AtlasView(path, f"a{i}", field=f"ATLAS[{i}]")
            self.views[v.key] = v
        self.curves = {}                # atlas key -> the continued branches drawn over its diagram
        for path in branches:
            c = continuation_curves(path)
            keys = [k for k, v in self.views.items() if v.swept == [c["param"]] and v.scene.system.name == c["system"]]
            if not keys:
                raise InputError("--branches", f"{c['label']} continues {c['system']} in {c['param']}: no "
                                 "one-parameter atlas of that system and parameter is named",
                                 "an atlas swept over the continuation parameter")
            for k in keys:
                self.curves.setdefault(k, []).append(c)
        self.scenes_dir = Path(scenes_dir).resolve()
        self.token = token or secrets.token_urlsafe(24)
        self.jobs = Jobs(self.scenes_dir / ".jobs", workers=workers)
        self._lock = threading.Lock()
        self._registered = set()
        self.httpd = ThreadingHTTPServer((LOOPBACK, port), _handler(self))
        self.httpd.daemon_threads = True
        self._serving = False
        self.port = self.httpd.server_address[1]

    @property
    def url(self):
        return f"http://{LOOPBACK}:{self.port}/?token={self.token}"

    def serve_forever(self):
        self._serving = True
        self.httpd.serve_forever(poll_interval=0.2)

    def start(self):
        """Serve from a background thread (tests, notebooks); ``close`` stops it."""
        t = threading.Thread(target=self.serve_forever, name="explore-http", daemon=True)
        self._serving = True
        t.start()
        return self

    def close(self):
        if self._serving:               # shutdown() waits for a loop that was never started otherwise
            self.httpd.shutdown()
        self.httpd.server_close()
        self.jobs.close()
        for v in self.views.values():
            v.close()

    # -- checks

    def allowed_hosts(self):
        return {f"{LOOPBACK}:{self.port}", f"localhost:{self.port}"}

    def check(self, handler, query):
        host = handler.headers.get("Host", "")
        if host not in self.allowed_hosts():
            raise Refused(HTTPStatus.FORBIDDEN, f"Host {host!r} is not this server (DNS rebinding?)")
        origin = handler.headers.get("Origin")
        if origin is not None and origin not in {f"http://{h}" for h in self.allowed_hosts()}:
            raise Refused(HTTPStatus.FORBIDDEN, f"Origin {origin!r} is not this server")
        site = handler.headers.get("Sec-Fetch-Site")
        if site is not None and site not in ("same-origin", "none"):
            raise Refused(HTTPStatus.FORBIDDEN, f"a {site} request")
        given = handler.headers.get(TOKEN_HEADER) or (query.get("token") or [""])[0]
        if not hmac.compare_digest(given.encode(), self.token.encode()):
            raise Refused(HTTPStatus.FORBIDDEN, "no valid token (open the URL the server printed)")

    def view(self, key):
        with self._lock:
            v = self.views.get(key) if isinstance(key, str) else None
        if v is None:
            raise InputError("atlas", f"unknown atlas {key!r}", ", ".join(self.views))
        return v

    # -- answers

    def atlases(self):
        with self._lock:
            views = list(self.views.values())
        pairs = []
        for i, a in enumerate(views):
            for b in views[i + 1:]:
                if a.swept == b.swept and a.shape == b.shape and not a.branches and not b.branches and \
                        all(np.array_equal(a.ds[d].values, b.ds[d].values) for d in a.swept):
                    pairs.append([a.key, b.key])
        metas = [dict(v.meta(), continuation=len(self.curves.get(v.key, ()))) for v in views]
        return {"version": __version__, "atlases": metas, "pairs": pairs,
                "scenes_dir": str(self.scenes_dir)}

    def layer(self, q):
        v = self.view(_one(q, "atlas"))
        values, key = v.layer(_one(q, "layer"), _one(q, "branch", None))
        return {"shape": list(values.shape), "data": _b64(values), "key": key}

    def hover(self, q):
        """Every layer the tooltip reads, in one answer."""
        v = self.view(_one(q, "atlas"))
        branch = _one(q, "branch", None)
        out = {}
        for name in v.layers:
            values, key = v.layer(name, branch)
            out[name] = {"shape": list(values.shape), "data": _b64(values), "key": key}
        se = v.stderr(branch)
        if se is not None:
            out["lambda1_stderr"] = {"shape": list(se.shape), "data": _b64(se)}
        return out

    def difference(self, q):
        a, b = self.view(_one(q, "a")), self.view(_one(q, "b"))
        d = difference(a, b)
        if d is None:
            raise InputError("b", f"{b.label} is not over the grid of {a.label}", "two atlases over the same grid")
        values, key = d
        return {"shape": list(values.shape), "data": _b64(values), "key": key}

    def bifurcation(self, q):
        v = self.view(_one(q, "atlas"))
        x, y = v.bifurcation(_one(q, "coordinate"), _one(q, "branch", None))
        return {"n": int(x.size), "x": _b64(x), "y": _b64(y)}

    def continuation(self, q):
        v = self.view(_one(q, "atlas"))
        return {"curves": curves_for(self.curves.get(v.key, []), _one(q, "coordinate"))}

    def cell(self, q):
        v = self.view(_one(q, "atlas"))
        return v.cell(_index(_one(q, "index")), _one(q, "branch", None))

    def recompute(self, body):
        v = self.view(body.get("atlas"))
        index = v.index_of(body.get("index"))
        branch = v._branch(body.get("branch"))
        job = self.jobs.submit("cell", ("cell", v.key, index, branch), recompute_cell,
                               (str(v.path), list(index), branch))
        return job.to_dict()

    def job(self, q):
        job = self.jobs.get(_one(q, "id"))
        if job is None:
            raise InputError("id", "unknown job", "the id a recompute or box request answered")
        if job.kind == "box" and job.state == "done":
            self._register(job)
        return job.to_dict()

    def cancel(self, body):
        job = self.jobs.cancel(body.get("id"))
        if job is None:
            raise InputError("id", "unknown job", "the id a recompute or box request answered")
        return job.to_dict()

    def figure(self, q):
        job = self.jobs.get(_one(q, "job"))
        name = _one(q, "name")
        if job is None or job.result is None or name not in FIGURE_NAMES or name not in job.result.get("figures", ()):
            raise Refused(HTTPStatus.NOT_FOUND, "no such figure")
        return (job.outdir / f"{name}.png").read_bytes()

    def box(self, body):
        v = self.view(body.get("atlas"))
        scene = v.box_scene(body.get("box"), body.get("num"))
        self.scenes_dir.mkdir(parents=True, exist_ok=True)
        path = self.scenes_dir / f"{scene.name}.yaml"
        if path.resolve().parent != self.scenes_dir:       # never outside the directory chosen at start
            raise Refused(HTTPStatus.FORBIDDEN, "a scene name that leaves the scenes directory")
        tmp = path.with_name(path.name + ".tmp")
        tmp.write_text(scene.to_yaml())
        tmp.replace(path)
        atlas = self.scenes_dir / f"{scene.name}.nc"
        chunk = self.scenes_dir / f"{scene.name}.chunk.nc"
        out = {"scene": str(path), "name": scene.name, "n_points": scene.n_points,
               "commands": [f"stickslip sweep {path} --out {chunk}", f"stickslip merge {chunk} --out {atlas}"],
               "mpi": f"mpiexec -n 2 stickslip sweep {path} --out {chunk}"}
        if body.get("run") is True:
            job = self.jobs.submit("box", ("box", scene.name), sweep_box, (str(path), str(atlas)))
            out["job"] = job.to_dict()
        return out

    def _register(self, job):
        """A box sweep that ended: its atlas joins the page's list (once)."""
        with self._lock:
            if job.id in self._registered:
                return
            self._registered.add(job.id)
            key = f"a{len(self.views)}"
            self.views[key] = AtlasView(job.result["atlas"], key)
        job.result["key"] = key


def _one(q, name, default=InputError):
    v = q.get(name)
    if v is None or not v:
        if default is InputError:
            raise InputError(name, "missing", f"the query parameter {name}=...")
        return default
    return v[0] if isinstance(v, list) else v


def _index(text):
    try:
        return [int(s) for s in str(text).split(",")]
    except ValueError:
        raise InputError("index", f"not integers: {text!r}", "comma-separated grid indices") from None


def _handler(explorer):
    get_routes = {"/api/atlases": lambda q: explorer.atlases(), "/api/layer": explorer.layer,
                  "/api/hover": explorer.hover, "/api/difference": explorer.difference,
                  "/api/bifurcation": explorer.bifurcation, "/api/continuation": explorer.continuation,
                  "/api/cell": explorer.cell, "/api/job": explorer.job}
    post_routes = {"/api/recompute": explorer.recompute, "/api/cancel": explorer.cancel, "/api/box": explorer.box}

    class Handler(BaseHTTPRequestHandler):
        server_version = f"stickslip-explore/{__version__}"

        def log_request(self, code="-", size="-"):
            ok = str(getattr(code, "value", code)).startswith(("2", "3"))
            level = (logging.INFO if explorer.verbose else logging.DEBUG) if ok else logging.WARNING
            log.log(level, "%s %s", self.requestline.replace(explorer.token, "<token>"), getattr(code, "value", code))

        def log_error(self, fmt, *args):
            log.error("%s", (fmt % args).replace(explorer.token, "<token>"))

        def log_message(self, fmt, *args):
            log.info("%s", (fmt % args).replace(explorer.token, "<token>"))

        def _send(self, status, body, ctype):
            self.send_response(status)
            self.send_header("Content-Type", ctype)
            self.send_header("Content-Length", str(len(body)))
            for k, v in SECURITY_HEADERS.items():
                self.send_header(k, v)
            self.end_headers()
            if self.command != "HEAD":
                self.wfile.write(body)

        def _json(self, status, obj):
            self._send(status, json.dumps(obj).encode(), "application/json")

        def _dispatch(self, routes, arg_of):
            url = urlsplit(self.path)
            query = parse_qs(url.query)
            try:
                explorer.check(self, query)
                if self.command == "GET" and url.path in STATIC:
                    name, ctype = STATIC[url.path]
                    body = resources.files(__package__).joinpath("static", name).read_bytes()
                    if name == "index.html":        # the page's own requests carry the token
                        body = body.replace(b"{{token}}", explorer.token.encode())
                    return self._send(HTTPStatus.OK, body, ctype)
                if self.command == "GET" and url.path == "/api/figure":
                    return self._send(HTTPStatus.OK, explorer.figure(query), "image/png")
                route = routes.get(url.path)
                if route is None:
                    raise Refused(HTTPStatus.NOT_FOUND, f"no such page {url.path!r}")
                self._json(HTTPStatus.OK, route(arg_of(query)))
            except Refused as exc:
                self._json(exc.status, {"error": str(exc)})
            except InputError as exc:
                self._json(HTTPStatus.BAD_REQUEST, {"error": str(exc), "field": exc.field, "allowed": exc.allowed})
            except Exception as exc:    # noqa: BLE001 -- one failed answer, logged; the server goes on
                self.log_error("%s on %s: %s", type(exc).__name__, url.path, exc)
                self._json(HTTPStatus.INTERNAL_SERVER_ERROR, {"error": f"{type(exc).__name__}: {exc}"})

        def do_GET(self):
            self._dispatch(get_routes, lambda q: q)

        def do_POST(self):
            self._dispatch(post_routes, lambda q: self._body())

        def _body(self):
            if self.headers.get("Content-Type", "").split(";")[0].strip() != "application/json":
                raise Refused(HTTPStatus.UNSUPPORTED_MEDIA_TYPE, "a POST must be application/json")
            try:
                n = int(self.headers.get("Content-Length", "0"))
            except ValueError:
                n = -1
            if not 0 <= n <= MAX_BODY:
                raise Refused(HTTPStatus.REQUEST_ENTITY_TOO_LARGE, f"a body of 0..{MAX_BODY} bytes")
            try:
                body = json.loads(self.rfile.read(n) or b"{}")
            except ValueError:
                raise InputError("body", "not JSON", "a JSON object") from None
            if not isinstance(body, dict):
                raise InputError("body", "not a JSON object", "a JSON object")
            return body

    return Handler
