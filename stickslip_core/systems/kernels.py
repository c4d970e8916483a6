"""Dispatch from an integer system id to the system's compiled RHS, Jacobian and Hessian
directional derivative.

The integrators receive the id as a plain integer and call ``rhs(sid, ...)``: a jitted
function passed as an argument, or a jitclass, would make numba miss its on-disk cache in
every new process, so the selection is a branch on a compile-time table instead.

Built-in systems have small ids (``IDS``), one branch each. A system added from outside the
package (``systems.plugins``) is compiled into one C function of the fixed signature
``PLUGIN_SIGNATURE`` (a numba ``cfunc``), and its id *is* that function's address, at least
``PLUGIN_MIN_ID`` (no code lives in the first pages of an address space): the last branch of
each kernel calls through the address (``_call_plugin``, an ``inttoptr`` and a call), so the
driver is compiled once for every system and stays in the on-disk cache, and a plugin costs one
indirect call per evaluation. Addresses belong to one process: ``plugins`` hands them out when a
system is first used there (``PLUGIN_IDS``) and nothing stores them.

``integrators.records.problem`` refuses an id that is neither in ``IDS`` nor in ``PLUGIN_IDS``
(``systems.get_system`` refuses unknown names before that); a kernel reached with another small
id anyway gives a NaN field, which every integrator stops on (status nonfinite).
"""
import numba as nb
from llvmlite import ir
from numba import types
from numba.extending import intrinsic

from . import bautin, bistable, harmonic, hyperrossler, lorenz, lure, stickslip, torus

STICKSLIP, LORENZ, HYPERROSSLER = 0, 1, 2
STICKSLIP_EXACT = 3  # event-driven: its mode fields are the hooks of integrators.exact
HARMONIC = 4  # 3 is the exact stick-slip model, which has its own kernel
LURE, BAUTIN, BISTABLE, TORUS = 5, 6, 7, 8
IDS = (STICKSLIP, LORENZ, HYPERROSSLER, STICKSLIP_EXACT, HARMONIC, LURE, BAUTIN, BISTABLE, TORUS)
NAN = float("nan")

# A plugin's C kernel: int64 kernel(int64 op, double *x, double *p, double *a, double *b,
# double *out), op one of the codes below; arrays are C-contiguous, J row-major n x n.
PLUGIN_SIGNATURE = types.int64(types.int64, *([types.CPointer(types.float64)] * 5))
OP_RHS = 0        # out = f(x)
OP_JAC = 1        # out = J(x)
OP_RHS_JAC = 2    # a = f(x), out = J(x), bitwise the values of OP_RHS and OP_JAC
OP_HESS_VEC = 3   # out = (d/dx [J(x) a]) b
OP_CONTACTS = 4   # out = the slip velocities of the friction contacts; returns their number
OP_HESSIAN = 5    # out = the tensor d2f_i/dx_j dx_k (n x n x n); returns 0 if the plugin has none
PLUGIN_MIN_ID = 1 << 16
PLUGIN_IDS = set()  # the addresses handed out in this process (systems.plugins)


@intrinsic
def _call_plugin(typingctx, sid, op, x, p, a, b, out):
    """The C kernel at address ``sid`` called with op and the arrays' data pointers."""
    sig = types.int64(types.int64, types.int64, x, p, a, b, out)

    def codegen(context, builder, signature, args):
        double_p = ir.DoubleType().as_pointer()
        ptrs = [builder.bitcast(context.make_array(ty)(context, builder, val).data, double_p)
                for ty, val in zip(signature.args[2:], args[2:])]
        fnty = ir.FunctionType(ir.IntType(64), [ir.IntType(64)] + [double_p] * 5)
        fn = builder.inttoptr(args[0], fnty.as_pointer())
        return builder.call(fn, [args[1], *ptrs])

    return sig, codegen


@nb.njit(cache=True, _nrt=False)
def rhs(sid, x, p, out):
    """out[:] = f(x; p)."""
    if sid == STICKSLIP:
        stickslip.rhs(x, p, out)
    elif sid == LORENZ:
        lorenz.rhs(x, p, out)
    elif sid == HARMONIC:
        harmonic.rhs(x, p, out)
    elif sid == HYPERROSSLER:
        hyperrossler.rhs(x, p, out)
    elif sid == LURE:
        lure.rhs(x, p, out)
    elif sid == BAUTIN:
        bautin.rhs(x, p, out)
    elif sid == BISTABLE:
        bistable.rhs(x, p, out)
    elif sid == TORUS:
        torus.rhs(x, p, out)
    elif sid >= PLUGIN_MIN_ID:
        _call_plugin(sid, OP_RHS, x, p, x, x, out)
    else:                       # no such system: a non-finite field stops the integration
        out[:] = NAN


@nb.njit(cache=True, _nrt=False)
def jac(sid, x, p, J):
    """J[:, :] = df/dx (x; p), analytic."""
    if sid == STICKSLIP:
        stickslip.jac(x, p, J)
    elif sid == LORENZ:
        lorenz.jac(x, p, J)
    elif sid == HARMONIC:
        harmonic.jac(x, p, J)
    elif sid == HYPERROSSLER:
        hyperrossler.jac(x, p, J)
    elif sid == LURE:
        lure.jac(x, p, J)
    elif sid == BAUTIN:
        bautin.jac(x, p, J)
    elif sid == BISTABLE:
        bistable.jac(x, p, J)
    elif sid == TORUS:
        torus.jac(x, p, J)
    elif sid >= PLUGIN_MIN_ID:
        _call_plugin(sid, OP_JAC, x, p, x, x, J)
    else:                       # no such system: a non-finite field stops the integration
        J[:, :] = NAN


@nb.njit(cache=True, _nrt=False)
def rhs_jac(sid, x, p, out, J):
    """out[:] = f(x; p) and J = df/dx in one call: a system that shares work between the two
    (the stick-slip model's arctangents, a plugin's common subexpressions) has its own
    ``rhs_jac``; the others are rhs, then jac."""
    if sid == STICKSLIP:
        stickslip.rhs_jac(x, p, out, J)
    elif sid >= PLUGIN_MIN_ID:
        _call_plugin(sid, OP_RHS_JAC, x, p, out, x, J)
    else:
        rhs(sid, x, p, out)
        jac(sid, x, p, J)


@nb.njit(cache=True, _nrt=False)
def hess_vec(sid, x, p, v, u, out):
    """out[:] = (d/dx [J(x) v]) u = sum_jk d2f/dx_j dx_k v_j u_k, analytic: the Hessian
    coupling of the variational equation, the off-diagonal block of the extended Jacobian."""
    if sid == STICKSLIP:
        stickslip.hess_vec(x, p, v, u, out)
    elif sid == LORENZ:
        lorenz.hess_vec(x, p, v, u, out)
    elif sid == HARMONIC:
        harmonic.hess_vec(x, p, v, u, out)
    elif sid == HYPERROSSLER:
        hyperrossler.hess_vec(x, p, v, u, out)
    elif sid == LURE:
        lure.hess_vec(x, p, v, u, out)
    elif sid == BAUTIN:
        bautin.hess_vec(x, p, v, u, out)
    elif sid == BISTABLE:
        bistable.hess_vec(x, p, v, u, out)
    elif sid == TORUS:
        torus.hess_vec(x, p, v, u, out)
    elif sid >= PLUGIN_MIN_ID:
        _call_plugin(sid, OP_HESS_VEC, x, p, v, u, out)
    else:                       # no such system: a non-finite field stops the integration
        out[:] = NAN


@nb.njit(cache=True, _nrt=False)
def hessian(sid, x, p, T, u, v, out):
    """T[i, j, k] = d2 f_i / dx_j dx_k at x, for i, j, k < n = T.shape[1] (T may have more
    slabs: only the first n are written). The stick-slip model and the plugins generated from
    SymPy write the tensor directly; any other system is probed with hess_vec on pairs of unit
    vectors, n (n + 1) / 2 calls (the derivatives are symmetric in j, k); u, v, out are n-vector
    scratch."""
    if sid == STICKSLIP:
        stickslip.hessian(x, p, T)
        return
    if sid >= PLUGIN_MIN_ID and _call_plugin(sid, OP_HESSIAN, x, p, x, x, T) != 0:
        return
    n = T.shape[1]
    for r in range(n):
        u[r] = 0.0
        v[r] = 0.0
    for j in range(n):
        u[j] = 1.0
        for k in range(j, n):
            v[k] = 1.0
            hess_vec(sid, x, p, u, v, out)
            for i in range(n):
                T[i, j, k] = out[i]
                T[i, k, j] = out[i]
            v[k] = 0.0
        u[j] = 0.0


@nb.njit(cache=True, _nrt=False)
def slip_velocities(sid, x, p, out):
    """Relative velocity of each friction contact into out; returns the number of contacts."""
    if sid == STICKSLIP:
        stickslip.slip_velocities(x, p, out)
        return stickslip.N_CONTACTS
    if sid >= PLUGIN_MIN_ID:
        return _call_plugin(sid, OP_CONTACTS, x, p, x, x, out)
    return 0
