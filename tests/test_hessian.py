"""The Hessian directional derivative hess_vec(x, p, v, u) = (d/dx [J(x) v]) u of every smooth
system against central differences of the analytic Jacobian, its bilinearity and symmetry, and
the stick-slip friction's curvature f''(w) against differences of f'(w)."""
import numpy as np
import pytest

from stickslip_core.systems import REGISTRY, get_system, kernels
from stickslip_core.systems.stickslip import friction_curvature, friction_slope

SMOOTH = [name for name, s in REGISTRY.items() if not s.exact]


def _params(system):
    params = system.params()
    if system.name == "stickslip":
        # eps moderate so that central differences resolve f'' (its scale is 1/eps); every
        # coefficient non-zero so that no term of the Hessian is tested against zero
        params.update(eps=50.0, gamma=0.7, alpha0=0.05, alpha1=0.02, beta=1.3, beta2=0.3)
    return system.param_vector(params)


def _random_states(system, rng, k=20):
    x0 = np.array(system.default_x0)
    scale = np.maximum(1.0, np.abs(x0))
    xs = [x0 + scale * rng.uniform(-1, 1, system.dim) for _ in range(k)]
    if system.name == "stickslip":
        # also states that creep within a few 1/eps of the belt speed, where f'' is largest
        v0 = system.defaults["v0"]
        for _ in range(k):
            x = x0 + rng.uniform(-1, 1, 4)
            x[[1, 3]] = v0 + rng.uniform(-0.05, 0.05, 2)
            xs.append(x)
    return xs


def _jv(system, x, p, v):
    J = np.zeros((system.dim, system.dim))
    kernels.jac(system.sid, x, p, J)
    return J @ v


@pytest.mark.parametrize("name", SMOOTH)
def test_hess_vec_matches_central_differences_of_the_jacobian(name):
    system = get_system(name)
    rng = np.random.default_rng(7)
    p = _params(system)
    n = system.dim
    out = np.empty(n)
    worst = 0.0
    for x in _random_states(system, rng):
        v, u = rng.normal(size=n), rng.normal(size=n)
        kernels.hess_vec(system.sid, x, p, v, u, out)
        # fourth-order central difference (its truncation error stays below 1e-6 at creep states)
        h = 1e-4
        d1 = _jv(system, x + h * u, p, v) - _jv(system, x - h * u, p, v)
        d2 = _jv(system, x + 2 * h * u, p, v) - _jv(system, x - 2 * h * u, p, v)
        fd = (8.0 * d1 - d2) / (12.0 * h)
        # relative to the size of the Hessian term (harmonic: exactly zero)
        scale = max(np.max(np.abs(fd)), 1e-300)
        if np.max(np.abs(fd)) == 0.0:
            assert np.all(out == 0.0), (name, x, out)
            continue
        worst = max(worst, np.max(np.abs(out - fd)) / scale)
    assert worst < 1e-6, (name, worst)


@pytest.mark.parametrize("name", SMOOTH)
def test_hess_vec_is_bilinear_and_symmetric(name):
    """d2f/dx_j dx_k is symmetric in j, k: H(v) u = H(u) v; and linear in each argument."""
    system = get_system(name)
    rng = np.random.default_rng(8)
    p = _params(system)
    n = system.dim
    a, b, c = np.empty(n), np.empty(n), np.empty(n)
    for x in _random_states(system, rng, k=5):
        v, u, w = rng.normal(size=(3, n))
        kernels.hess_vec(system.sid, x, p, v, u, a)
        kernels.hess_vec(system.sid, x, p, u, v, b)
        np.testing.assert_allclose(a, b, rtol=1e-13, atol=1e-13 * max(1.0, np.max(np.abs(a))))
        kernels.hess_vec(system.sid, x, p, v, 2.0 * u + w, b)
        kernels.hess_vec(system.sid, x, p, v, w, c)
        np.testing.assert_allclose(b, 2.0 * a + c, rtol=1e-12, atol=1e-12 * max(1.0, np.max(np.abs(b))))


def test_friction_curvature_matches_differences_of_the_slope():
    """f''(w) of the smoothed law against central differences of the analytic f'(w), at eps = 1e3
    (the default) over slip and creep velocities on both sides of w = 0, and its jump
    -8 eps gamma / pi across w = 0 (f is C^2, not C^3)."""
    eps, gamma = 1e3, 3.0
    for w in np.concatenate([np.linspace(-2, 2, 41), np.geomspace(1e-5, 1e-2, 13), -np.geomspace(1e-5, 1e-2, 13)]):
        if w == 0.0:
            continue
        h = 1e-4 * max(abs(w), 1e-6)
        fd = (friction_slope(w + h, eps, gamma) - friction_slope(w - h, eps, gamma)) / (2 * h)
        assert abs(friction_curvature(w, eps, gamma) - fd) < 1e-6 * max(abs(fd), 1.0), (w, fd)
    tiny = 1e-12
    jump = friction_curvature(tiny, eps, gamma) - friction_curvature(-tiny, eps, gamma)
    assert jump == pytest.approx(-8.0 * eps * gamma / np.pi, rel=1e-6)
    assert friction_curvature(0.0, eps, gamma) == 0.0


@pytest.mark.parametrize("name", SMOOTH)
def test_hessian_tensor_contracts_to_hess_vec(name):
    """kernels.hessian's tensor T[i, j, k] = d2 f_i / dx_j dx_k (the stick-slip model's own
    four entries, the generic probing elsewhere) gives sum_jk T[:, j, k] v_j u_k = H(v) u."""
    system = get_system(name)
    rng = np.random.default_rng(9)
    p = _params(system)
    n = system.dim
    T = np.full((n + 1, n, n), np.nan)       # the extra slab must stay untouched
    scratch = np.empty((3, n))
    out = np.empty(n)
    for x in _random_states(system, rng, k=5):
        kernels.hessian(system.sid, x, p, T, scratch[0], scratch[1], scratch[2])
        assert np.isnan(T[n]).all()
        np.testing.assert_array_equal(T[:n], T[:n].transpose(0, 2, 1))
        v, u = rng.normal(size=(2, n))
        kernels.hess_vec(system.sid, x, p, v, u, out)
        np.testing.assert_allclose(np.einsum("ijk,j,k->i", T[:n], v, u), out, rtol=1e-12,
                                   atol=1e-12 * max(1.0, np.max(np.abs(out))))
