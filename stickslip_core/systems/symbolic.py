"""A system written once as SymPy expressions: its Jacobian and second derivatives generated as
numba kernels (``symbolic_system``).

The right-hand side f(x; p) is differentiated symbolically (Meurer et al. 2017, SymPy, PeerJ
Comput. Sci. 3:e103): J = df/dx, and the directional second derivative that the variational
equations' stiff solver and the Hessian need, out_i = sum_jk d2f_i/dx_j dx_k v_j u_k, and the
full tensor d2f_i/dx_j dx_k (one call instead of n (n + 1) / 2 probes, the Rosenbrock step's
exact extended Jacobian, ``kernels.hessian``). All are printed as straight-line Python with
common subexpressions taken out once (``sympy.cse``) and compiled by numba
(``systems.plugins``). f and J share one elimination, and ``rhs``, ``jac`` and ``rhs_jac`` each
evaluate the same statements (those their outputs need), so the fused call is bitwise the two
apart, as the integrators assume.

Symbols are made real before differentiating, so that |w| differentiates to sgn(w); where a kink
|w| meets a factor that vanishes there (arctan(eps w) |w|), the DiracDelta of the second
derivative is dropped: the derivatives are the pointwise ones off the kink, as the built-in
model's f'' (``systems.stickslip.friction_curvature``).
"""
import sympy as sp
from sympy.printing.pycode import PythonCodePrinter

from ..errors import InputError
from .plugins import Kernel, describe, key_of, make_system, module_source


class _Printer(PythonCodePrinter):
    """Python with ``math`` functions, symbols as array entries, floats to the last bit."""

    def __init__(self, names):
        super().__init__({"fully_qualified_modules": True, "standard": "python3"})
        self._names = names

    def _print_Symbol(self, expr):
        return self._names.get(expr, super()._print_Symbol(expr))

    def _print_Float(self, expr):
        return repr(float(expr))


def _real(symbols):
    return [sp.Symbol(str(s), real=True) for s in symbols]


def _expressions(name, fld, exprs, allowed):
    """SymPy expressions with every symbol replaced by its real twin in ``allowed`` (by name)."""
    by_name = {str(s): s for s in allowed}
    out = []
    for i, e in enumerate(exprs):
        try:
            e = sp.sympify(e)
        except (sp.SympifyError, TypeError) as exc:
            raise InputError(f"{name}.{fld}[{i}]", f"not an expression ({exc})", "a SymPy expression") from None
        unknown = sorted(str(s) for s in e.free_symbols if str(s) not in by_name)
        if unknown:
            raise InputError(f"{name}.{fld}[{i}]", f"symbols {', '.join(unknown)} are neither states nor parameters",
                             ", ".join(by_name))
        out.append(e.subs({s: by_name[str(s)] for s in e.free_symbols}))
    return out


def _needed(temps, outputs):
    """The (symbol, value) pairs of ``temps`` that ``outputs`` need, in their order."""
    index = {t: i for i, (t, _) in enumerate(temps)}
    need, stack = set(), [s for e in outputs for s in e.free_symbols if s in index]
    while stack:
        t = stack.pop()
        if t not in need:
            need.add(t)
            stack += [s for s in temps[index[t]][1].free_symbols if s in index]
    return [(t, v) for t, v in temps if t in need]


def _function(signature, temps, targets, printer):
    """An njit function: the temporaries its ``targets`` ((lvalue, expression)) need, then them."""
    lines = ["", "", '@nb.njit(cache=True, error_model="numpy", _nrt=False)', f"def {signature}:"]
    lines += [f"    {printer.doprint(t)} = {printer.doprint(v)}" for t, v in _needed(temps, [e for _, e in targets])]
    lines += [f"    {lhs} = {printer.doprint(e)}" for lhs, e in targets]
    if len(lines) == 4:
        lines.append("    pass")
    return "\n".join(lines) + "\n"


def generate(states, params, rhs, contacts=()):
    """The kernels' source (rhs, jac, rhs_jac, hess_vec, slip_velocities, hessian) of f = ``rhs`` in the
    real symbols ``states`` and ``params``, and the symbolic Jacobian (a SymPy Matrix)."""
    n = len(states)
    f = sp.Matrix(rhs)
    J = f.jacobian(states)
    v, u = _real(f"_v{j}" for j in range(n)), _real(f"_u{j}" for j in range(n))
    names = {s: f"x[{i}]" for i, s in enumerate(states)}
    names.update({s: f"p[{i}]" for i, s in enumerate(params)})
    names.update({s: f"v[{i}]" for i, s in enumerate(v)})
    names.update({s: f"u[{i}]" for i, s in enumerate(u)})
    printer = _Printer(names)
    f_t = [(f"out[{i}]", f[i]) for i in range(n)]
    J_t = [(f"J[{i}, {j}]", J[i, j]) for i in range(n) for j in range(n)]
    temps, reduced = sp.cse([e for _, e in f_t + J_t], symbols=sp.numbered_symbols("_t", real=True))
    f_r = [(lhs, e) for (lhs, _), e in zip(f_t, reduced[:n])]
    J_r = [(lhs, e) for (lhs, _), e in zip(J_t, reduced[n:])]
    H = [[[sp.diff(J[i, j], states[k]).replace(sp.DiracDelta, lambda *a: sp.S.Zero) for k in range(n)]
          for j in range(n)] for i in range(n)]
    hv = [sp.Add(*[H[i][j][k] * v[j] * u[k] for j in range(n) for k in range(n)]) for i in range(n)]
    h_temps, h_red = sp.cse(hv, symbols=sp.numbered_symbols("_h", real=True))
    T_t = [(f"T[{i}, {j}, {k}]", H[i][j][k]) for i in range(n) for j in range(n) for k in range(n)]
    T_temps, T_red = sp.cse([e for _, e in T_t], symbols=sp.numbered_symbols("_s", real=True))
    c_temps, c_red = sp.cse(list(contacts), symbols=sp.numbered_symbols("_c", real=True))
    body = "".join([
        _function("rhs(x, p, out)", temps, f_r, printer),
        _function("jac(x, p, J)", temps, J_r, printer),
        _function("rhs_jac(x, p, out, J)", temps, f_r + J_r, printer),
        _function("hess_vec(x, p, v, u, out)", h_temps, [(f"out[{i}]", e) for i, e in enumerate(h_red)], printer),
        _function("slip_velocities(x, p, out)", c_temps, [(f"out[{i}]", e) for i, e in enumerate(c_red)], printer),
        _function("hessian(x, p, T)", T_temps, [(lhs, e) for (lhs, _), e in zip(T_t, T_red)], printer),
    ])
    for fn in ("sign", "DiracDelta", "Heaviside"):
        if f"{fn}(" in body.replace("math.copysign(", ""):
            raise InputError("rhs", f"the generated kernels need {fn}, which numba cannot evaluate",
                             "expressions in elementary functions, Abs and sign")
    return body, J


def symbolic_system(name, states, params, rhs, *, defaults, x0, section, contacts=(), summary="", reference="",
                    positive=(), nonnegative=(), bounds=None):
    """A ``System`` from SymPy expressions: ``rhs[i]`` is d states[i]/dt in the symbols (or names)
    ``states`` and ``params``; ``contacts`` the slip velocities of the friction contacts (for the
    stick fractions; a contact sticks while |w| < stick_threshold / eps); ``defaults`` a value per
    parameter, ``positive``/``nonnegative``/``bounds`` ({name: (low, high)}) their ranges;
    ``section`` the default Poincare section ``STATE=VALUE[:DIR]``. Every error is an InputError
    naming the field (``NAME.rhs[2]``, ``NAME.defaults``, ...)."""
    desc = describe(name, states, params, defaults, x0, section, positive, nonnegative, bounds, len(contacts))
    xs, ps = _real(desc["states"]), _real(desc["params"])
    if len(rhs) != len(xs):
        raise InputError(f"{name}.rhs", f"{len(rhs)} expressions for {len(xs)} states", "one per state")
    f = _expressions(name, "rhs", rhs, xs + ps)
    c = _expressions(name, "contacts", contacts, xs + ps)
    fingerprint = key_of("symbolic", list(desc["states"]), list(desc["params"]),
                         [sp.srepr(e) for e in f], [sp.srepr(e) for e in c])

    def make_source():       # differentiated and printed only where the cache has no module of this key
        body, _ = generate(xs, ps, f, c)
        return module_source(f"Kernels of the symbolic system {name}: f, J = df/dx, d2f/dx2 (v, u).",
                             "symbolic.symbolic_system", fingerprint, body, len(xs), len(ps), len(c), True)
    equations = "\n".join(f"d{s}/dt = {sp.sstr(e)}" for s, e in zip(desc["states"], f))
    if c:
        equations += "\ncontacts (slip velocities): " + ", ".join(sp.sstr(e) for e in c)
    return make_system(desc, Kernel(fingerprint, make_source), summary, equations, reference, fingerprint)


def jacobian(system_states, system_params, rhs):
    """The SymPy Jacobian of ``rhs`` in real symbols of the given names (for checks against the
    generated kernel)."""
    xs, ps = _real(system_states), _real(system_params)
    return sp.Matrix(_expressions("system", "rhs", rhs, xs + ps)).jacobian(xs)
