"""Systems as data: index constants, analytic Jacobians against finite differences, validation."""
import numpy as np
import pytest

from harness.derivatives import fd_jacobian
from stickslip_core.errors import InputError
from stickslip_core.systems import REGISTRY, get_system, kernels

SMOOTH = [name for name, s in REGISTRY.items() if not s.exact]


@pytest.mark.parametrize("name", list(REGISTRY))
def test_index_constants_match_parameter_names(name):
    mod = REGISTRY[name].module
    for i, pname in enumerate(mod.PARAM_NAMES):
        assert getattr(mod, pname.upper()) == i


def _random_states(system, rng, k=20):
    x0 = np.array(system.default_x0)
    scale = np.maximum(1.0, np.abs(x0))
    return [x0 + scale * rng.uniform(-1, 1, system.dim) for _ in range(k)]


@pytest.mark.parametrize("name", SMOOTH)
def test_jacobian_matches_central_differences(name):
    system = get_system(name)
    rng = np.random.default_rng(1)
    params = system.params()
    if name == "stickslip":
        params.update(eps=50.0, gamma=0.7, alpha0=0.05, alpha1=0.02, beta2=0.3)
    p = system.param_vector(params)
    n = system.dim
    J = np.zeros((n, n))
    for x in _random_states(system, rng):
        kernels.jac(system.sid, x, p, J)
        Jfd = fd_jacobian(system, x, p)
        err = np.max(np.abs(J - Jfd)) / max(1.0, np.max(np.abs(J)))
        assert err < 1e-6, (name, x, err)


@pytest.mark.parametrize("name", SMOOTH)
def test_rhs_jac_is_rhs_and_jac_bitwise(name):
    """The fused evaluation the integrators use with tangent vectors gives exactly the values of
    rhs and jac apart (the stick-slip model shares its arctangents; states on both sides of
    w = 0 and exactly at it, where sgn is 0)."""
    system = get_system(name)
    rng = np.random.default_rng(2)
    params = system.params()
    p = system.param_vector(params)
    n = system.dim
    states = _random_states(system, rng)
    if name == "stickslip":
        states += [np.array([0.1, params["v0"], -0.2, params["v0"] + 1e-9]), np.array([0.0, params["v0"], 0.0, 0.0])]
    for x in states:
        f, J, f2, J2 = np.empty(n), np.zeros((n, n)), np.empty(n), np.full((n, n), np.nan)
        kernels.rhs(system.sid, x, p, f)
        kernels.jac(system.sid, x, p, J)
        kernels.rhs_jac(system.sid, x, p, f2, J2)
        assert f.tobytes() == f2.tobytes() and J.tobytes() == J2.tobytes(), (name, x)


def test_stickslip_rhs_is_eq7_with_the_fixed_signs():
    """The coupling is +alpha0 (y1' - y2') in the second equation (Eq. 7, not Eq. 8's print)
    and beta2 > 0 hardens the springs."""
    s = get_system("stickslip")
    params = s.params(dict(alpha0=0.5, alpha1=0.0, alpha2=0.0, beta=1.0, beta1=0.0, beta2=0.2, gamma=0.0,
                           v0=0.0, eps=1e3, xi1=1.0, xi2=1.0))
    p = s.param_vector(params)
    out = np.empty(4)
    # velocities equal to the belt's (v0 = 0): no friction; y1 = 1: restoring -(1 + beta2) + y2
    kernels.rhs(s.sid, np.array([1.0, 0.0, 0.0, 0.0]), p, out)
    assert out[1] == pytest.approx(-1.0 - 0.2)
    assert out[3] == pytest.approx(1.0)
    # y1' = 1 > y2' = 0: damper pushes mass 2 forward with +alpha0 (y1' - y2'); friction (2/pi) atan(1e3)
    kernels.rhs(s.sid, np.array([0.0, 1.0, 0.0, 0.0]), p, out)
    f = 2 / np.pi * np.arctan(1e3)
    assert out[1] == pytest.approx(-f - 0.5)
    assert out[3] == pytest.approx(+0.5)


def test_bad_parameters_name_the_field():
    s = get_system("stickslip")
    with pytest.raises(InputError, match="params.bogus"):
        s.params({"bogus": 1})
    with pytest.raises(InputError, match="xi2: must be > 0"):
        s.params({"xi2": 0})
    with pytest.raises(InputError, match="finite"):
        s.params({"gamma": float("inf")})
    with pytest.raises(InputError, match="x0: needs 4 values"):
        s.initial_state([1, 2, 3])
    with pytest.raises(InputError, match="system: unknown system 'nope'"):
        get_system("nope")


@pytest.mark.parametrize("name", list(REGISTRY))
def test_every_system_fits_the_kernels_contact_slots(name):
    """The kernels count stick times and stick onsets in MAX_CONTACTS slots (numba does not
    check the bounds): no system may have more contacts."""
    from stickslip_core.integrators import layout as L
    assert REGISTRY[name].n_contacts <= L.MAX_CONTACTS
    assert L.ACC_LOG0 - L.ACC_STICK0 == L.MAX_CONTACTS
