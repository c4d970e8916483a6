"""ROS34PW2 (Rang & Angermann 2005): coefficients, kernel, measured orders, stiffness, and the
stick-slip model, checked against independent truth (order conditions, scipy's DOP853, analytic
stick phases, Liouville's formula, published Lorenz exponents, DP5 at tight tolerance)."""
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from stickslip_core.integrators import METHODS, SCHEMES, layout as L, records
from stickslip_core.integrators.control import error_norm, pi_factor
from stickslip_core.integrators.driver import advance
from stickslip_core.integrators.rosenbrock import apply_inverse, invert, ros_step
from stickslip_core.integrators.tableaus import ROS34PW2
from stickslip_core.integrators.variational import extended_rhs
from stickslip_core.lyapunov import exponents_from_run
from stickslip_core.orbit import resolve_method, run_orbit, starts_stiff
from stickslip_core.settings import Settings
from stickslip_core.systems import get_system

TAB = ROS34PW2
S = TAB.stages
ONE = np.ones(S)
SC = SCHEMES["ros34pw2"]

FIG3 = (dict(gamma=3, beta=1, v0=0.2, alpha0=0, alpha1=0, alpha2=0, beta1=0.1, beta2=0.1, xi1=0.1, xi2=0.1),
        (0.0, 0.2, 0.0, 0.2))
FIG7 = (dict(gamma=3, beta=0.5, v0=0.2, alpha0=0.1, alpha1=0, alpha2=0, beta1=0.1, beta2=0.1, xi1=0.1, xi2=0.1),
        (0.0, 0.0, 0.12, 0.0))


# --- coefficients -------------------------------------------------------------------------

def w_order_conditions(b, alpha, G):
    """Residuals of the order conditions of a W-method up to order 3. Derived from the Taylor
    expansion of k_i = h f(y0 + sum_j alpha_ij k_j) + h T sum_j gamma_ij k_j for an ARBITRARY
    matrix T (Steihaug & Wolfbrandt 1979; Hairer & Wanner 1996, IV.7): elementary differentials
    with a T-vertex are absent from the exact solution, so their weights must vanish."""
    a = alpha @ ONE
    return {
        "b e = 1": b @ ONE - 1.0,
        "b alpha e = 1/2": b @ a - 0.5,
        "b Gamma e = 0": b @ G @ ONE,
        "b (alpha e)^2 = 1/3": b @ a ** 2 - 1.0 / 3.0,
        "b alpha alpha e = 1/6": b @ alpha @ a - 1.0 / 6.0,
        "b alpha Gamma e = 0": b @ alpha @ G @ ONE,
        "b Gamma alpha e = 0": b @ G @ a,
        "b Gamma Gamma e = 0": b @ G @ G @ ONE,
    }


def test_ros34pw2_satisfies_the_w_order_conditions():
    cond = w_order_conditions(TAB.b_sol, TAB.alpha, TAB.gamma_matrix)
    assert max(abs(v) for v in cond.values()) < 1e-14, cond          # order 3 for any T
    emb = w_order_conditions(TAB.b_emb, TAB.alpha, TAB.gamma_matrix)
    first3 = list(emb)[:3]
    assert max(abs(emb[k]) for k in first3) < 1e-14, emb               # embedded: order 2 ...
    assert max(abs(emb[k]) for k in list(emb)[3:]) > 1e-3, emb         # ... and not 3
    assert (TAB.order, TAB.error_order, METHODS["ros34pw2"].q) == (3, 2, 3.0)


def stability_function(b, z):
    Bm = TAB.alpha + TAB.gamma_matrix
    return 1.0 + z * (b @ np.linalg.solve(np.eye(S) - z * Bm, ONE))


def test_ros34pw2_is_stiffly_accurate_and_l_stable():
    np.testing.assert_allclose(TAB.b_sol, (TAB.alpha + TAB.gamma_matrix)[-1], atol=1e-15)
    np.testing.assert_allclose(np.diag(TAB.gamma_matrix), TAB.gamma, rtol=0)   # one iteration matrix per step
    # A-stable: the only pole, 1/gamma, lies in the right half-plane, and |R| <= 1 on the
    # imaginary axis (maximum principle); L-stable: R(-inf) = 0.
    y = np.concatenate([-np.logspace(-3, 8, 400), np.logspace(-3, 8, 400)])
    assert max(abs(stability_function(TAB.b_sol, 1j * v)) for v in y) <= 1.0 + 1e-12
    assert abs(stability_function(TAB.b_sol, -1e12)) < 1e-10
    assert abs(stability_function(TAB.b_sol, -1.0) - math.exp(-1.0)) < 1e-2


# --- numpy references of the method (the published k-form and the kernel's u-form) --------

def lorenz_f(x, sigma=16.0, r=40.0, b=4.0):
    return np.array([sigma * (x[1] - x[0]), r * x[0] - x[1] - x[0] * x[2], x[0] * x[1] - b * x[2]])


def lorenz_j(x, sigma=16.0, r=40.0, b=4.0):
    return np.array([[-sigma, sigma, 0.0], [r - x[2], -1.0, -x[0]], [x[1], x[0], -b]])


def k_form_step(f, T, y, h):
    """The method as printed: (I - h gamma T) k_i = h f(y + sum alpha_ij k_j) + h T sum gamma_ij k_j."""
    M = np.eye(y.size) - h * TAB.gamma * T
    k = []
    for i in range(S):
        Yi = y + sum(TAB.alpha[i, j] * k[j] for j in range(i))
        rhs = h * f(Yi) + h * T @ sum((TAB.gamma_matrix[i, j] * k[j] for j in range(i)), np.zeros_like(y))
        k.append(np.linalg.solve(M, rhs))
    return y + sum(TAB.b_sol[i] * k[i] for i in range(S)), y + sum(TAB.b_emb[i] * k[i] for i in range(S))


def u_form_step(f, T, y, h):
    """The transformed method with the kernel's scheme (what ros_step computes); returns
    (y1, raw error estimate)."""
    gam = SC.gamma
    M = np.eye(y.size) / (h * gam) - T
    u = []
    for i in range(S):
        Yi = y + sum(SC.A[i, j] * u[j] for j in range(i))
        rhs = f(Yi) + sum((SC.C[i, j] * u[j] / h for j in range(i)), np.zeros_like(y))
        u.append(np.linalg.solve(M, rhs))
    return y + sum(SC.b[i] * u[i] for i in range(S)), sum(SC.e[i] * u[i] for i in range(S))


def test_scheme_arrays_are_the_published_method():
    """The transformation u_i = sum gamma_ij k_j (Hairer & Wanner 1996, Eq. 7.25) with the
    scheme's arrays gives the published method bit for bit up to rounding, for any T."""
    rng = np.random.default_rng(1)
    y = np.array([1.0, 2.0, 25.0])
    T = lorenz_j(y) + rng.normal(size=(3, 3)) * 3.0
    for h in (1e-3, 0.02):
        y1, yhat = k_form_step(lorenz_f, T, y, h)
        u1, err = u_form_step(lorenz_f, T, y, h)
        np.testing.assert_allclose(u1, y1, rtol=1e-13, atol=1e-13)
        np.testing.assert_allclose(err, y1 - yhat, rtol=1e-10, atol=1e-13)   # y1 - yhat cancels digits


def test_gauss_jordan_inverse_solves_like_numpy():
    """The inverse with partial pivoting (a zero leading pivot needs the row swap) applied to a
    block at an offset solves like numpy and leaves the rest alone; a singular matrix is refused."""
    rng = np.random.default_rng(2)
    for M in (rng.normal(size=(4, 4)), np.array([[0.0, 1, 2], [1, 0, 3], [4, -3, 8.0]]),
              np.diag([1e-8, 1.0, 1e8]) @ rng.normal(size=(3, 3))):
        n = M.shape[0]
        Minv = np.zeros((n, n))
        assert invert(M.copy(), n, Minv)
        x = rng.normal(size=n + 2)
        rhs = x.copy()
        apply_inverse(Minv, n, x, 2, np.zeros(n))      # solves the block at offset 2
        np.testing.assert_allclose(x[2:], np.linalg.solve(M, rhs[2:]), rtol=1e-12)
        np.testing.assert_array_equal(x[:2], rhs[:2])
    assert not invert(np.zeros((3, 3)), 3, np.zeros((3, 3)))
    assert not invert(np.array([[1.0, 2.0], [2.0, 4.0]]), 2, np.zeros((2, 2)))


def _kernel_arrays(n, m):
    N = n * (1 + m) + 1
    return dict(K=np.zeros((S + 1, N)), W=np.zeros((S + 1, N)), z_new=np.zeros(N), z_tmp=np.zeros(N),
                err=np.zeros(N), J=np.zeros((n, n)), Minv=np.zeros((n, n)), Mw=np.zeros((n + 1, n)),
                Hs=np.zeros((n + max(m, 1), n, n)), counts=np.zeros(2, dtype=np.int64))


def _kernel_step(sid, p, z, h, n, m, need_div, w):
    ros_step(sid, p, z, h, SC, n, m, need_div, w["K"], w["W"], w["z_new"],
             w["z_tmp"], w["err"], w["J"], False, w["Minv"], w["Mw"], w["Hs"], w["counts"])


def test_kernel_is_the_reference_step_with_the_filtered_error():
    lor = get_system("lorenz")
    p = lor.param_vector(lor.params())
    z = np.array([1.0, 2.0, 25.0, 0.0])
    w = _kernel_arrays(3, 0)
    extended_rhs(lor.sid, p, z, 3, 0, False, w["K"][0], w["J"])
    h = 0.01
    _kernel_step(lor.sid, p, z, h, 3, 0, False, w)
    y1, raw = u_form_step(lorenz_f, lorenz_j(z[:3]), z[:3], h)
    np.testing.assert_allclose(w["z_new"][:3], y1, rtol=1e-13)
    # the error estimate is filtered by (I - h gamma J)^-1 (Shampine 1980)
    filt = np.linalg.solve(np.eye(3) - h * TAB.gamma * lorenz_j(z[:3]), raw)
    np.testing.assert_allclose(w["err"][:3], filt, rtol=1e-10, atol=1e-16)
    np.testing.assert_allclose(w["K"][S][:3], lorenz_f(w["z_new"][:3]), rtol=1e-14)   # FSAL slot
    assert tuple(w["counts"]) == (S, 1)     # 4 RHS (3 stages + f(y1)), 1 Jacobian


# --- measured orders -----------------------------------------------------------------------

def _lorenz_extended_reference(z0, T):
    """State, one tangent vector and the divergence integral by scipy's DOP853 at 1e-13."""
    def F(t, z):
        x, v = z[:3], z[3:6]
        J = lorenz_j(x)
        return np.concatenate([lorenz_f(x), J @ v, [np.trace(J)]])
    return solve_ivp(F, (0.0, T), z0, method="DOP853", rtol=1e-13, atol=1e-13).y[:, -1]


def _kernel_fixed_steps(z0, T, nsteps):
    lor = get_system("lorenz")
    p = lor.param_vector(lor.params())
    n, m = 3, 1
    w = _kernel_arrays(n, m)
    z = z0.copy()
    extended_rhs(lor.sid, p, z, n, m, True, w["K"][0], w["J"])
    h = T / nsteps
    for _ in range(nsteps):
        _kernel_step(lor.sid, p, z, h, n, m, True, w)
        z[:] = w["z_new"]
        w["K"][0] = w["K"][S]
    return z


def test_measured_order_three_for_state_and_tangent_vector():
    """The tangent vector is advanced with the block-diagonal T = diag(J, J, 0), i.e. without
    the Hessian coupling d(J v)/dx: the W-property keeps order 3 for it, too."""
    z0 = np.array([1.0, 1.0, 20.0, 0.6, -0.8, 0.0, 0.0])
    T = 0.5
    ref = _lorenz_extended_reference(z0, T)
    errs_x, errs_v = [], []
    for nsteps in (100, 200, 400):
        z = _kernel_fixed_steps(z0, T, nsteps)
        errs_x.append(np.max(np.abs(z[:3] - ref[:3])))
        errs_v.append(np.max(np.abs(z[3:6] - ref[3:6])))
    for errs in (errs_x, errs_v):
        rate = math.log2(errs[-2] / errs[-1])
        assert abs(rate - 3.0) < 0.3, (errs, rate)


def test_order_is_kept_with_a_perturbed_jacobian():
    """W-property: with T = J + a fixed O(|J|) perturbation the measured order is still 3."""
    rng = np.random.default_rng(3)
    D = rng.normal(size=(3, 3)) * 10.0
    y0 = np.array([1.0, 1.0, 20.0])
    T_end = 0.5
    ref = solve_ivp(lambda t, y: lorenz_f(y), (0.0, T_end), y0, method="DOP853", rtol=1e-13, atol=1e-13).y[:, -1]
    errs = {}
    for label, pert in (("exact", 0.0), ("perturbed", 1.0)):
        errs[label] = []
        for nsteps in (100, 200, 400):
            y, h = y0.copy(), T_end / nsteps
            for _ in range(nsteps):
                y = u_form_step(lorenz_f, lorenz_j(y) + pert * D, y, h)[0]
            errs[label].append(np.max(np.abs(y - ref)))
        rate = math.log2(errs[label][-2] / errs[label][-1])
        assert abs(rate - 3.0) < 0.3, (label, errs[label], rate)
    assert abs(errs["perturbed"][-1] / errs["exact"][-1] - 1.0) > 0.1    # the perturbation is felt


def _harmonic_fixed_step(h, T=10.0):
    """x'' = -x, x(0) = 1, v(0) = 0 through the driver with fixed steps h: the error at T
    against cos/sin, and that of the section x = 0 downwards (t = pi/2 + 2 pi k, v = -1)."""
    sysm = get_system("harmonic")
    p = sysm.param_vector(sysm.params())
    cfg = np.zeros(L.N_CFG)
    cfg[[L.RTOL, L.ATOL, L.H_MAX, L.ESCAPE_NORM, L.H_FIXED]] = [1e-6, 1e-6, 10.0, 1e9, h]
    icfg = np.zeros(L.N_ICFG, dtype=np.int64)
    icfg[L.MAX_STEPS] = 10**8
    icfg[L.CONTROLLER] = L.CTRL_FIXED
    icfg[L.FAMILY] = L.FAMILY_ROSENBROCK
    icfg[L.SECTION_INDEX] = 0
    icfg[L.SECTION_DIRECTION] = L.DIR_DOWN
    z = np.array([1.0, 0.0, 0.0])
    poinc = np.zeros((16, 3))
    stats = np.zeros(L.N_STATS, dtype=np.int64)
    status, t = advance(records.problem(sysm.sid, p, cfg, icfg, SC),
                        records.Track(z, np.zeros(L.ACC_LOG0 + 1), poinc, stats, np.zeros(L.N_CSTATE)), 0.0, T, True)
    assert status == L.OK and t == T and stats[L.N_DECOMP] == stats[L.N_STEPS]
    k = stats[L.N_STORED]
    t_exact = np.pi / 2 + 2 * np.pi * np.arange(k)      # x = cos t crosses 0 downwards
    sec_err = max(np.max(np.abs(poinc[:k, 0] - t_exact)), np.max(np.abs(poinc[:k, 2] + 1)))
    return max(abs(z[0] - math.cos(T)), abs(z[1] + math.sin(T))), sec_err


def test_measured_order_three_on_the_harmonic_oscillator_through_the_driver():
    """Known solution x = cos t; the section points come from the cubic Hermite interpolant."""
    errs = [_harmonic_fixed_step(h) for h in (0.1, 0.05, 0.025)]
    rate = math.log2(errs[-2][0] / errs[-1][0])
    assert abs(rate - 3.0) < 0.3, errs
    assert math.log2(errs[-2][1] / errs[-1][1]) > 2.7, errs


# --- stiffness -----------------------------------------------------------------------------

LAMBDA_PR = 1e6


def _pr_f(Y):
    """y' = -1e6 (y - cos t), autonomised: Y = (y, t)."""
    return np.array([-LAMBDA_PR * (Y[0] - math.cos(Y[1])), 1.0])


def _pr_j(Y):
    return np.array([[-LAMBDA_PR, -LAMBDA_PR * math.sin(Y[1])], [0.0, 0.0]])


def _pr_exact(t, y0=0.0):
    lam = LAMBDA_PR
    return lam * (lam * math.cos(t) + math.sin(t)) / (lam ** 2 + 1) + (y0 - lam ** 2 / (lam ** 2 + 1)) * math.exp(-lam * t)


def test_l_stable_on_a_stiff_forced_problem_without_step_size_collapse():
    """y' = -1e6 (y - cos t), y(0) = 0 (off the slow manifold by 1), adaptive steps with the
    project's error norm and PI controller and the filtered estimate: steps grow to the slow
    scale (h lambda ~ 1e5), the transient is damped, and the solution is accurate."""
    rtol = atol = 1e-6
    Y = np.array([0.0, 0.0])
    h, err_old, t_end = 1e-4, 1e-4, 10.0
    n_acc = n_rej = 0
    max_err, h_max_seen = 0.0, 0.0
    while Y[1] < t_end:
        h = min(h, t_end - Y[1])
        T = _pr_j(Y)
        y1, raw = u_form_step(_pr_f, T, Y, h)
        est = np.linalg.solve(np.eye(2) - h * TAB.gamma * T, raw)
        en = error_norm(est, Y, y1, 1, rtol, atol, 1, rtol)
        ok = en <= 1.0
        fac = pi_factor(en, err_old, 3.0, ok)
        if ok:
            err_old = max(en, 1e-4)
            Y = y1
            n_acc += 1
            h_max_seen = max(h_max_seen, h)
            if Y[1] > 1e-3:
                max_err = max(max_err, abs(Y[0] - _pr_exact(Y[1])))
        else:
            n_rej += 1
        h *= fac
        assert n_acc + n_rej < 5000, "step size collapsed"
    assert n_acc < 500 and h_max_seen > 0.05      # steps of the slow scale, h lambda > 5e4
    assert max_err < 1e-5, max_err


def test_stick_phase_at_contraction_rate_1e6_is_cheap_and_exact():
    """Fig. 3's masses start on the belt (y = 0, y' = v0) and stay stuck until the spring force
    beta1 y + beta2 y^3 reaches the static limit (y ~ 2 at t ~ 10): meanwhile y(t) = v0 t up
    to the creep w = O(1/eps). With eps chosen so that (2/pi) eps / xi = 1e6, explicit steps
    would be < 3.3e-6 (2.4e6 of them up to t = 8)."""
    params, x0 = FIG3
    params = dict(params, eps=1e6 * 0.1 * math.pi / 2)
    s = Settings(method="ros34pw2", rtol=1e-6, atol=1e-8, transient=0.0, time=8.0, n_history=2, n_batches=2)
    run = run_orbit("stickslip", params, x0, s)
    assert run.status == "ok"
    assert run.stats["n_steps"] < 400, run.stats
    np.testing.assert_allclose(run.x_final, [1.6, 0.2, 1.6, 0.2], atol=1e-4)
    np.testing.assert_allclose(run.stick_time / 8.0, 1.0)


# --- the stick-slip model at eps = 1e3 -----------------------------------------------------

def _run(params_x0, method, rtol, T, m=1, **kw):
    params, x0 = params_x0
    s = Settings(method=method, rtol=rtol, atol=rtol * 1e-2, transient=0.0, time=T, exponents=m,
                 n_history=10, n_batches=5, **kw)
    run = run_orbit("stickslip", params, x0, s)
    assert run.status == "ok", run.message
    return run


def test_sticking_fig3_agrees_with_dp5_at_20x_fewer_steps():
    T = 50.0
    ros = _run(FIG3, "ros34pw2", 1e-5, T)
    dp5 = _run(FIG3, "dp5", 1e-5, T)
    ref = _run(FIG3, "dp5", 1e-10, T)
    assert np.all(ros.stick_time / T > 0.8)                          # it really sticks
    lam = [exponents_from_run(r).values[0] for r in (ros, ref)]
    assert abs(lam[0] - lam[1]) < 2e-5, lam
    assert len(ros.poincare) == len(ref.poincare) >= 3
    # phase error ~ rtol T = 5e-4 (measured 1.6e-4; 8e-5 with the tangent vectors at rtol itself)
    np.testing.assert_allclose(ros.poincare[:, 0], ref.poincare[:, 0], atol=2.5e-4)
    np.testing.assert_allclose(ros.poincare[:, 1:], ref.poincare[:, 1:], atol=1e-5)
    assert dp5.stats["n_steps"] > 20 * ros.stats["n_steps"], (dp5.stats, ros.stats)


def test_full_spectrum_of_a_sticking_case_obeys_liouville():
    """Fig. 7 (both masses stick at first): sum of the four exponents = mean divergence (to
    1e-5 with the tangent vectors at rtol 1e-6, the default tangent_tol_factor over rtol 1e-7)."""
    run = _run(FIG7, "ros34pw2", 1e-7, 2.0, m=4)
    ex = exponents_from_run(run)
    assert np.all(run.stick_time / 2.0 > 0.5)
    assert abs(ex.values.sum() - ex.divergence_mean) < 1e-5 * abs(ex.divergence_mean), (ex.values, ex.divergence_mean)
    assert ex.values[-1] < -1000.0                                    # the stiff contraction


def test_symmetric_saddle_cycle_stays_on_its_invariant_subspace():
    """Fig. 3 is symmetric (xi1 = xi2, alpha1 = alpha2, beta = 1) and starts on y1 = y2, a
    transversally unstable cycle (lambda1 > 0). The exact flow and DP5 stay on the subspace; the
    Rosenbrock step must too (symmetrised solves), while a 1e-9 nudge must still leave it."""
    T = 300.0
    run = _run(FIG3, "ros34pw2", 1e-5, T)
    assert run.x_final[0] == run.x_final[2] and run.x_final[1] == run.x_final[3]
    assert np.array_equal(run.poincare[:, 1], run.poincare[:, 3])
    lam1 = exponents_from_run(run).values[0]
    assert lam1 > 0.05
    params, x0 = FIG3
    nudged = _run((params, (0.0, 0.2, 1e-9, 0.2)), "ros34pw2", 1e-5, T)
    assert np.max(np.abs(nudged.poincare[:, 1] - nudged.poincare[:, 3])) > 1e-3


def test_lorenz_exponents_by_ros34pw2():
    s = Settings(method="ros34pw2", rtol=1e-6, atol=1e-8, transient=20.0, time=500.0, exponents=3,
                 section="z=35:-", n_history=20, n_batches=10)
    ex = exponents_from_run(run_orbit("lorenz", None, None, s))
    np.testing.assert_allclose(ex.values, [1.37, 0.0, -22.37], atol=0.02)
    assert abs(ex.values.sum() - ex.divergence_mean) < 1e-4 * 21.0


def test_auto_picks_the_switch_and_where_it_starts_stiff():
    """auto: the per-step DP5/Rodas5P switch on the friction model for up to two exponents, DP5
    otherwise; the switch starts with Rodas5P where a mass sticks at a high contraction rate and
    the velocity weakening makes it stick much of the time (benchmarks/stiff.py)."""
    sysm = get_system("stickslip")
    fig7 = sysm.params(FIG7[0])
    for rtol in (1e-4, 1e-6, 1e-8, 1e-10):
        for m in (0, 1, 2):
            s = Settings(method="auto", rtol=rtol, exponents=m)
            assert resolve_method(sysm, fig7, s) == "switch" and starts_stiff(sysm, fig7, s)
    # the lower tangent vectors live in the stiff directions: every method must resolve them
    for m in (3, 4):
        assert resolve_method(sysm, fig7, Settings(method="auto", rtol=1e-8, exponents=m)) == "dp5"
    one = Settings(method="auto", exponents=1)
    # the Fig. 9 default point (contraction rate 637, it does not stick), a soft law, weak weakening
    assert not starts_stiff(sysm, sysm.params(), one)
    assert not starts_stiff(sysm, dict(fig7, eps=1e2), one)
    assert not starts_stiff(sysm, dict(fig7, gamma=0.15), one)
    assert starts_stiff(sysm, dict(fig7, gamma=0.15, eps=1e5), one)   # rate 6.4e5: stiff whatever gamma
    assert resolve_method(get_system("lorenz"), get_system("lorenz").params(), one) == "dp5"
    assert resolve_method(sysm, fig7, Settings(method="ros34pw2")) == "ros34pw2"


@pytest.mark.extensive
@pytest.mark.parametrize("case", ["fig17", "fig18"])
def test_long_sticking_runs_agree_with_dp5(case):
    """2000 time units of Figs. 17 (periodic) and 18 (chaotic): lambda1 of ROS34PW2 at rtol 1e-6
    and of DP5 at 1e-9 agree within the batch-means error (plus 1e-4), at far fewer steps."""
    cases = {
        "fig17": (dict(gamma=3, beta=0.04, v0=0.2, alpha0=0.1, alpha1=0.03, alpha2=0, beta1=0.31, beta2=0.1,
                       xi1=0.12, xi2=2), (0.0, 0.7, 0.0, 0.0)),
        "fig18": (dict(gamma=2.09, beta=0.984, v0=0.043, alpha0=0.01, alpha1=0, alpha2=0.015, beta1=0.31,
                       beta2=0.108, xi1=0.07, xi2=2.23), (0.0, 5.0, 0.0, -5.0)),
    }
    ros = _run(cases[case], "ros34pw2", 1e-6, 2000.0)
    dp5 = _run(cases[case], "dp5", 1e-9, 2000.0)
    a, b = exponents_from_run(ros), exponents_from_run(dp5)
    assert abs(a.values[0] - b.values[0]) < 3 * max(a.stderr[0], b.stderr[0]) + 1e-4, (a.values, b.values, a.stderr)
    assert dp5.stats["n_steps"] > 3 * ros.stats["n_steps"]


# === Rodas5P (Steinebach 2023) with the exact extended Jacobian ===========================

from stickslip_core.integrators.tableaus import RODAS5P  # noqa: E402

R5 = RODAS5P
S5 = R5.stages
SC5 = SCHEMES["rodas5p"]
A5, B5, E5, P5 = SC5.A, SC5.b, SC5.e, SC5.P


def rooted_trees(order):
    """All rooted trees with ``order`` vertices, each as the sorted tuple of its subtrees (the
    single vertex is ()). 1, 1, 2, 4, 9, 20 trees of orders 1..6 (Butcher 2008, Table 300)."""
    if order == 1:
        return [()]
    found = set()

    def forests(remaining, smallest):
        """Multisets of subtrees with ``remaining`` vertices, in non-increasing (size, tree)."""
        if remaining == 0:
            yield ()
            return
        for k in range(remaining, 0, -1):
            for t in rooted_trees(k):
                key = (k, t)
                if smallest is not None and key > smallest:
                    continue
                for rest in forests(remaining - k, key):
                    yield (t,) + rest

    for f in forests(order - 1, None):
        found.add(tuple(sorted(f)))
    return sorted(found)


def tree_size(t):
    return 1 + sum(tree_size(u) for u in t)


def tree_density(t):
    """gamma(t) = |t| prod gamma(subtrees): the exact solution's B-series is 1/gamma(t)."""
    g = tree_size(t)
    for u in t:
        g *= tree_density(u)
    return g


def rosenbrock_weights(t, alpha, G):
    """B-series coefficients k_i(t) of the stages of k_i = h f(y0 + sum_j alpha_ij k_j) +
    h f'(y0) sum_{j<=i} gamma_ij k_j: the first term gives prod_l (alpha k(t_l)) for
    t = [t_1..t_r] (Hairer, Lubich & Wanner 2006, III.1), the Jacobian term adds
    (Gamma k)(t_1) for r = 1 (f'(y0) F(t_1) = F([t_1]))."""
    w = np.ones(alpha.shape[0])
    for u in t:
        w = w * (alpha @ rosenbrock_weights(u, alpha, G))
    if len(t) == 1:
        w = w + G @ rosenbrock_weights(t[0], alpha, G)
    return w


def rosenbrock_residuals(b, alpha, G, order):
    """max |b . k(t) - 1/gamma(t)| over the trees of each order 1..order (the order conditions
    of Rosenbrock methods with the exact Jacobian, Hairer & Wanner 1996, IV.7)."""
    return [max(abs(b @ rosenbrock_weights(t, alpha, G) - 1.0 / tree_density(t)) for t in rooted_trees(q))
            for q in range(1, order + 1)]


def test_rooted_tree_counts():
    assert [len(rooted_trees(q)) for q in range(1, 7)] == [1, 1, 2, 4, 9, 20]
    assert tree_density(((), ())) == 3 and tree_density((((),),)) == 6


def test_rosenbrock_b_series_confirms_ros34pw2_order_three():
    """Cross-check of the B-series code on the colleague-verified W-method: with T = J it is a
    Rosenbrock method of order exactly 3."""
    res = rosenbrock_residuals(TAB.b_sol, TAB.alpha, TAB.gamma_matrix, 4)
    assert max(res[:3]) < 1e-14 and res[3] > 1e-3, res


def test_rodas5p_satisfies_the_rosenbrock_order_conditions():
    """All 17 conditions of order 5 (and not those of order 6); the embedded method all 8 of
    order 4 (and not order 5)."""
    res = rosenbrock_residuals(R5.b_sol, R5.alpha, R5.gamma_matrix, 6)
    assert max(res[:5]) < 1e-13 and res[5] > 1e-4, res
    emb = rosenbrock_residuals(R5.b_emb, R5.alpha, R5.gamma_matrix, 5)
    assert max(emb[:4]) < 1e-13 and emb[4] > 1e-4, emb
    assert (R5.order, R5.error_order, METHODS["rodas5p"].q) == (5, 4, 5.0)


def test_rodas5p_is_not_a_w_method():
    """With an approximate T its order drops: the W-conditions of order 3 fail. This is why
    the kernel uses the exact extended Jacobian (Hessian coupling included) for it."""
    e, b, alpha, G = np.ones(S5), R5.b_sol, R5.alpha, R5.gamma_matrix
    # weights of the elementary differentials with a T-vertex (absent from the exact solution)
    t_vertex = [b @ G @ e, b @ alpha @ G @ e, b @ G @ alpha @ e, b @ G @ G @ e]
    assert max(abs(v) for v in t_vertex) > 1e-2, t_vertex
    assert not R5.w_method and SC5.exact_jacobian


def test_rodas5p_scheme_arrays_are_the_published_coefficients():
    """The round trip transformed -> (alpha, Gamma, b) -> the kernel's scheme returns the printed
    coefficients, and the method is stiffly accurate twice (y1 and y1_hat are the last two
    stage values), so the error estimate is u_8."""
    a6 = np.array([-7.502846399306121, 2.561846144803919, -11.627539656261098, -0.18268767659942256,
                   0.030198172008377946])
    # the round trip solves with Gamma: its rounding is relative to the row's largest entry
    # (11.6), not to each entry (0.0302 comes back 3e-15 off with numpy 2.4)
    np.testing.assert_allclose(A5[5, :5], a6, rtol=1e-13, atol=1e-13)
    np.testing.assert_allclose(A5[7], np.concatenate([a6, [1.0, 1.0, 0.0]]), rtol=1e-13, atol=1e-13)
    assert A5.shape == (S5, S5) and SC5.C.shape == (S5, S5)
    assert SC5.C[3, 0] == pytest.approx(147.12150275711716, rel=1e-13)    # C41
    assert SC5.C[7, 6] == pytest.approx(-9.48861652309627, rel=1e-12)     # C87
    assert SC5.H[0, 0] == pytest.approx(25.948786856663858, rel=1e-15)    # h21
    np.testing.assert_allclose(B5, np.concatenate([a6, [1, 1, 1]]), rtol=1e-13, atol=1e-13)
    np.testing.assert_allclose(E5[:S5], np.eye(S5)[-1], atol=1e-13)
    beta = R5.alpha + R5.gamma_matrix
    np.testing.assert_allclose(R5.b_sol, beta[-1], atol=1e-14)
    np.testing.assert_allclose(R5.b_emb, beta[-2], atol=1e-14)
    assert SC5.gamma == pytest.approx(0.21193756319429014, rel=1e-15) and not SC5.filtered
    np.testing.assert_allclose(SC5.c, R5.alpha.sum(axis=1), atol=0)     # the Butcher nodes


def _stability(tab, b, z):
    Bm = tab.alpha + tab.gamma_matrix
    return 1.0 + z * (b @ np.linalg.solve(np.eye(tab.stages) - z * Bm, np.ones(tab.stages)))


def test_rodas5p_is_l_stable_with_an_l_stable_embedded_method():
    y = np.concatenate([-np.logspace(-3, 8, 300), np.logspace(-3, 8, 300)])
    for b in (R5.b_sol, R5.b_emb):
        assert max(abs(_stability(R5, b, 1j * v)) for v in y) <= 1.0 + 1e-12
        assert abs(_stability(R5, b, -1e12)) < 1e-9
    assert abs(_stability(R5, R5.b_sol, -1.0) - math.exp(-1.0)) < 1e-4


def test_rodas5p_dense_output_has_order_four():
    """y(theta) = y0 + sum_j u_j [m_j theta + sum_r H_rj theta^r (1 - theta)] satisfies the
    conditions b(theta) . k(t) = theta^|t| / gamma(t) for |t| <= 4 (not 5) at every theta, and
    the scheme's P evaluates it from K[1] = (y1 - y0)/h, K[1 + r] = D_r/h."""
    H = np.asarray(R5.dense)
    for th in (0.2, 0.5, 0.9):
        m_th = B5 * th + sum(H[r] * th ** (r + 1) * (1 - th) for r in range(H.shape[0]))
        b_th = R5.gamma_matrix.T @ m_th
        res = [max(abs(b_th @ rosenbrock_weights(t, R5.alpha, R5.gamma_matrix) - th ** q / tree_density(t))
                   for t in rooted_trees(q)) for q in range(1, 6)]
        assert max(res[:4]) < 1e-13 and res[4] > 1e-5, (th, res)
        poly = P5 @ th ** np.arange(1, P5.shape[1] + 1)          # weights of K[0..q+1]
        np.testing.assert_allclose(poly, [0.0, th] + [th ** r * (1 - th) for r in range(1, H.shape[0] + 1)],
                                   atol=1e-15)
    assert P5.shape[0] <= S5           # the rows K[1..q+1] are free stage rows after the step


# --- the kernel with the exact extended Jacobian ------------------------------------------

def _extended_reference(system, z0, T, m):
    sy = get_system(system)
    p = sy.param_vector(sy.params())
    n = sy.dim

    def F(t, z):
        out, J = np.zeros(z.size), np.zeros((n, n))
        extended_rhs(sy.sid, p, z, n, m, True, out, J)
        return out
    return solve_ivp(F, (0.0, T), z0, method="DOP853", rtol=1e-13, atol=1e-13).y[:, -1]


def _rodas_fixed_steps(system, z0, T, nsteps, m, sc=SC5):
    sy = get_system(system)
    p = sy.param_vector(sy.params())
    n = sy.dim
    N = z0.size
    w = dict(K=np.zeros((S5 + 1, N)), W=np.zeros((S5 + 1, N)), z_new=np.zeros(N), z_tmp=np.zeros(N),
             err=np.zeros(N), J=np.zeros((n, n)), Minv=np.zeros((n, n)), Mw=np.zeros((n + 1, n)),
             Hs=np.zeros((n + max(m, 1), n, n)), counts=np.zeros(2, dtype=np.int64))
    z = z0.copy()
    extended_rhs(sy.sid, p, z, n, m, True, w["K"][0], w["J"])
    for _ in range(nsteps):
        ros_step(sy.sid, p, z, T / nsteps, sc, n, m, True, w["K"], w["W"], w["z_new"],
                 w["z_tmp"], w["err"], w["J"], False, w["Minv"], w["Mw"], w["Hs"], w["counts"])
        z[:] = w["z_new"]
        w["K"][0] = w["K"][S5]
    return z


def _measured_orders(system, sc, m=2, T=0.5, steps=(25, 50, 100)):
    n = get_system(system).dim
    rng = np.random.default_rng(4)
    z0 = np.zeros(n * (1 + m) + 1)
    z0[:n] = get_system(system).default_x0
    z0[n:n + n * m] = rng.normal(size=n * m)
    ref = _extended_reference(system, z0, T, m)
    errs = []
    for k in steps:
        z = _rodas_fixed_steps(system, z0, T, k, m, sc)
        errs.append([np.max(np.abs(z[:n] - ref[:n])), np.max(np.abs(z[n:-1] - ref[n:-1])), abs(z[-1] - ref[-1])])
    errs = np.array(errs)
    return np.log2(errs[-2] / errs[-1]), errs


@pytest.mark.parametrize("system", ["hyperrossler", "lorenz"])
def test_rodas5p_order_five_for_state_tangent_vectors_and_divergence(system):
    """Fixed steps against DOP853 at 1e-13 on systems whose Hessian coupling is non-zero: order 5
    for the state, two tangent vectors and the divergence integral (tau needs grad tr J: with
    hyperrossler tr J = a + x + d)."""
    rates, errs = _measured_orders(system, SC5)
    assert np.all(np.abs(rates[:2] - 5.0) < 0.35), (rates, errs)
    assert errs[-1, 2] < 1e-11 or abs(rates[2] - 5.0) < 0.5, (rates, errs)


def test_incremental_stages_are_the_full_stage_sums():
    """Rodas5P's stages 7 and 8 and its solution are the previous stage's argument plus its
    increment (a_7 = a_6 + e_6, a_8 = a_7 + e_7, m = a_8 + e_8; ROS34PW2's solution likewise):
    the flags say so, the coefficients agree, and the kernel's one-axpy path gives the full sums'
    result (flags cleared) to rounding, on the stick-slip model and on hyperrossler."""
    assert list(R5.increments) == [0, 0, 0, 0, 0, 0, 1, 1, 1]
    assert list(TAB.increments) == [0, 0, 0, 0, 1]
    a5 = A5[:S5]
    for i in range(1, S5):
        if R5.increments[i]:
            np.testing.assert_allclose(a5[i], a5[i - 1] + np.eye(S5)[i - 1], rtol=0, atol=1e-13)
    np.testing.assert_allclose(B5, a5[-1] + np.eye(S5)[-1], rtol=0, atol=1e-13)
    full = SC5._replace(increments=np.zeros_like(SC5.increments))
    for system in ("stickslip", "hyperrossler"):
        n = get_system(system).dim
        z0 = np.zeros(2 * n + 1)
        z0[:n] = get_system(system).default_x0
        z0[n:2 * n] = np.linspace(0.3, 0.7, n)
        a = _rodas_fixed_steps(system, z0, 0.2, 10, 1)
        b = _rodas_fixed_steps(system, z0, 0.2, 10, 1, full)
        np.testing.assert_allclose(a, b, rtol=1e-13, atol=1e-13)


def test_rodas5p_without_the_hessian_coupling_loses_its_tangent_order():
    """The same steps with the block-diagonal T of the W-methods (exact_jacobian off): the state
    keeps order 5 (its block is exact), the tangent vectors and tau fall to order 2."""
    rates, errs = _measured_orders("hyperrossler", SC5._replace(exact_jacobian=False))
    assert abs(rates[0] - 5.0) < 0.35 and rates[1] < 2.6 and rates[2] < 2.6, (rates, errs)


def _harmonic_rodas(h, T=10.0):
    """x'' = -x through the driver with fixed steps: error at T and of the section x = 0 down."""
    sysm = get_system("harmonic")
    p = sysm.param_vector(sysm.params())
    cfg = np.zeros(L.N_CFG)
    cfg[[L.RTOL, L.ATOL, L.H_MAX, L.ESCAPE_NORM, L.H_FIXED]] = [1e-6, 1e-6, 10.0, 1e9, h]
    icfg = np.zeros(L.N_ICFG, dtype=np.int64)
    icfg[L.MAX_STEPS] = 10**8
    icfg[L.CONTROLLER] = L.CTRL_FIXED
    icfg[L.FAMILY] = L.FAMILY_ROSENBROCK
    icfg[L.SECTION_INDEX] = 0
    icfg[L.SECTION_DIRECTION] = L.DIR_DOWN
    z = np.array([1.0, 0.0, 0.0])
    poinc = np.zeros((16, 3))
    stats = np.zeros(L.N_STATS, dtype=np.int64)
    status, t = advance(records.problem(sysm.sid, p, cfg, icfg, SC5),
                        records.Track(z, np.zeros(L.ACC_LOG0 + 1), poinc, stats, np.zeros(L.N_CSTATE)), 0.0, T, True)
    assert status == L.OK and t == T
    k = stats[L.N_STORED]
    t_exact = np.pi / 2 + 2 * np.pi * np.arange(k)
    sec_err = max(np.max(np.abs(poinc[:k, 0] - t_exact)), np.max(np.abs(poinc[:k, 2] + 1)))
    return max(abs(z[0] - math.cos(T)), abs(z[1] + math.sin(T))), sec_err


def test_rodas5p_order_five_and_its_dense_output_through_the_driver():
    """Known solution x = cos t: the step has order >= 5, and the section points found on the
    method's own continuous extension (order 4, local error O(h^5)) converge at order 5 too
    (a cubic Hermite interpolant, local error O(h^4), would stop at 4)."""
    errs = [_harmonic_rodas(h) for h in (0.2, 0.1, 0.05)]
    assert math.log2(errs[-2][0] / errs[-1][0]) > 4.7, errs      # at least 5 (5.8 on this linear problem)
    assert math.log2(errs[-2][1] / errs[-1][1]) > 4.6, errs


# --- the stick-slip model with Rodas5P ----------------------------------------------------

def test_rodas5p_full_spectrum_of_a_sticking_case_obeys_liouville():
    """Fig. 7 (both masses stick at first), four exponents: sum = mean divergence to 1e-5."""
    run = _run(FIG7, "rodas5p", 1e-7, 2.0, m=4)
    ex = exponents_from_run(run)
    assert np.all(run.stick_time / 2.0 > 0.5)
    assert abs(ex.values.sum() - ex.divergence_mean) < 1e-5 * abs(ex.divergence_mean), (ex.values, ex.divergence_mean)
    assert ex.values[-1] < -1000.0


def test_rodas5p_agrees_with_dp5_at_tight_tolerance_at_far_fewer_steps():
    """Fig. 3 over 50 time units (it sticks 90% of the time): lambda1 and the Poincare points of
    Rodas5P at rtol 1e-9 and of DP5 at 1e-11 agree to the integration error (tangent vectors
    at the state's rtol, as for a reference run: with the default factor 10 lambda1 differs by
    3e-9)."""
    T = 50.0
    ros = _run(FIG3, "rodas5p", 1e-9, T, tangent_tol_factor=1.0)
    ref = _run(FIG3, "dp5", 1e-11, T, tangent_tol_factor=1.0)
    assert np.all(ros.stick_time / T > 0.8)
    lam = [exponents_from_run(r).values[0] for r in (ros, ref)]
    assert abs(lam[0] - lam[1]) < 2e-9, lam                                        # measured 1.4e-10
    assert len(ros.poincare) == len(ref.poincare) >= 3
    np.testing.assert_allclose(ros.poincare[:, 0], ref.poincare[:, 0], atol=1e-8)    # 9.5e-10
    np.testing.assert_allclose(ros.poincare[:, 1:], ref.poincare[:, 1:], atol=1e-9)  # 1.3e-11
    assert ref.stats["n_steps"] > 15 * ros.stats["n_steps"], (ref.stats, ros.stats)  # 23


def test_rodas5p_symmetric_saddle_cycle_stays_on_its_invariant_subspace():
    """As for ROS34PW2: the symmetrised solves keep y1 = y2 bit for bit (the tangent blocks and
    the Hessian coupling do not feed back into the state), a 1e-9 nudge still leaves."""
    T = 300.0
    run = _run(FIG3, "rodas5p", 1e-6, T)
    assert run.x_final[0] == run.x_final[2] and run.x_final[1] == run.x_final[3]
    assert np.array_equal(run.poincare[:, 1], run.poincare[:, 3])
    assert exponents_from_run(run).values[0] > 0.05
    params, x0 = FIG3
    nudged = _run((params, (0.0, 0.2, 1e-9, 0.2)), "rodas5p", 1e-6, T)
    assert np.max(np.abs(nudged.poincare[:, 1] - nudged.poincare[:, 3])) > 1e-3


@pytest.mark.extensive
@pytest.mark.parametrize("case", ["fig17", "fig18"])
def test_rodas5p_long_sticking_runs_agree_with_dp5(case):
    """2000 time units of Figs. 17 and 18: lambda1 of Rodas5P at rtol 1e-8 and of DP5 at 1e-10
    agree within the batch-means error (plus 1e-6), at far fewer steps; four exponents of
    Rodas5P over 200 time units sum to the mean divergence."""
    cases = {
        "fig17": (dict(gamma=3, beta=0.04, v0=0.2, alpha0=0.1, alpha1=0.03, alpha2=0, beta1=0.31, beta2=0.1,
                       xi1=0.12, xi2=2), (0.0, 0.7, 0.0, 0.0)),
        "fig18": (dict(gamma=2.09, beta=0.984, v0=0.043, alpha0=0.01, alpha1=0, alpha2=0.015, beta1=0.31,
                       beta2=0.108, xi1=0.07, xi2=2.23), (0.0, 5.0, 0.0, -5.0)),
    }
    ros = _run(cases[case], "rodas5p", 1e-8, 2000.0)
    dp5 = _run(cases[case], "dp5", 1e-10, 2000.0)
    a, b = exponents_from_run(ros), exponents_from_run(dp5)
    assert abs(a.values[0] - b.values[0]) < 3 * max(a.stderr[0], b.stderr[0]) + 1e-6, (a.values, b.values)
    assert dp5.stats["n_steps"] > 10 * ros.stats["n_steps"]
    full = exponents_from_run(_run(cases[case], "rodas5p", 1e-8, 200.0, m=4))
    assert abs(full.values.sum() - full.divergence_mean) < 1e-5 * abs(full.divergence_mean), full.values


# --- the per-step switch between DP5 and Rodas5P (method "switch") ----------------------------

def test_switch_without_stiffness_is_dp5_bit_for_bit():
    """Where no step calls for the stiff solver (Lorenz, Fig. 9) the switch only measures: the run
    is DP5's to the last bit and makes no decomposition."""
    for system, params in (("lorenz", None), ("stickslip", None)):
        runs = [run_orbit(system, params, None, Settings(method=meth, transient=10.0, time=50.0, exponents=1))
                for meth in ("dp5", "switch")]
        assert runs[1].stats["n_decompositions"] == 0
        np.testing.assert_array_equal(runs[1].x_final, runs[0].x_final)
        np.testing.assert_array_equal(runs[1].seg_logs, runs[0].seg_logs)


def test_switch_on_a_sticking_cycle_uses_both_and_agrees_with_each():
    """The Fig. 12(b) cycle (xi2 = 1.2): the masses alternate slip and creep, so the switch runs
    both methods; lambda1 (about 0, periodic) and the section points agree with Rodas5P's and
    DP5's to their tolerance, the trace identity holds, and it costs fewer Rodas5P steps."""
    params = dict(gamma=2.03, beta=21, v0=0.2, alpha0=0.0045, alpha1=0.01, alpha2=0.19, beta1=0.12, beta2=0.2,
                  xi1=0.1, xi2=1.2)
    x0 = (-0.1, 0.0, 0.2, 0.0)
    s = dict(transient=200.0, time=200.0, n_history=20, n_batches=10)
    sw = run_orbit("stickslip", params, x0, Settings(method="switch", exponents=2, **s))
    ros = run_orbit("stickslip", params, x0, Settings(method="rodas5p", exponents=2, **s))
    dp5 = run_orbit("stickslip", params, x0, Settings(method="dp5", exponents=2, rtol=1e-10, atol=1e-12, **s))
    n_ros = sw.stats["n_decompositions"]
    assert 0.1 * sw.stats["n_steps"] < n_ros < 0.9 * sw.stats["n_steps"]
    assert n_ros < ros.stats["n_decompositions"]
    ex = [exponents_from_run(r) for r in (sw, ros, dp5)]
    assert abs(ex[0].values[0] - ex[2].values[0]) < 1e-5 and abs(ex[1].values[0] - ex[2].values[0]) < 1e-5
    assert abs(ex[0].values[0]) < 2e-3
    k = min(len(sw.poincare), len(dp5.poincare))
    assert k > 20 and np.max(np.abs(sw.poincare[:k, 1:] - dp5.poincare[:k, 1:])) < 1e-5
    full = run_orbit("stickslip", params, x0, Settings(method="switch", exponents=4, transient=0.0, time=20.0,
                                                       n_history=2, n_batches=2))
    e4 = exponents_from_run(full)
    assert abs(e4.values.sum() - e4.divergence_mean) < 1e-5 * abs(e4.divergence_mean)


def test_switch_keeps_the_symmetric_saddle_cycle():
    """Fig. 3's symmetric cycle is a saddle on y1 = y2 (lambda1 = 0.128, SPEC pitfalls): the
    switch must keep both the subspace and the transverse instability."""
    T = 300.0
    s = Settings(method="switch", rtol=1e-8, atol=1e-10, transient=0.0, time=T, exponents=1, n_history=10,
                 n_batches=2)
    run = run_orbit("stickslip", FIG3[0], FIG3[1], s)
    assert run.stats["n_decompositions"] > 0
    assert run.x_final[0] == run.x_final[2] and run.x_final[1] == run.x_final[3]
    assert exponents_from_run(run).values[0] > 0.05


def test_tangent_tolerance_factor_loosens_the_tangent_control_alone():
    """``tangent_tol_factor`` scales the tangent vectors' tolerance and nothing else: a run of
    the state alone is the same to the last bit, and on a sticking cycle (Fig. 7, the switch)
    the default factor 10 takes fewer steps than factor 1 at a lambda1 within 1e-6 of it
    (docs/defaults.md: 2e-8 apart over 2000 time units)."""
    T = 100.0
    a, b = (_run(FIG7, "switch", 1e-8, T, m=0, tangent_tol_factor=f) for f in (1.0, 10.0))
    np.testing.assert_array_equal(a.x_final, b.x_final)
    assert a.stats == b.stats
    one, ten = (_run(FIG7, "switch", 1e-8, T, tangent_tol_factor=f) for f in (1.0, 10.0))
    l1, l10 = (exponents_from_run(r).values[0] for r in (one, ten))
    assert abs(l1 - l10) < 1e-6, (l1, l10)
    assert ten.stats["n_steps"] < 0.95 * one.stats["n_steps"], (one.stats, ten.stats)


@pytest.mark.parametrize("method", ["dp5", "switch", "rodas5p"])
def test_loose_tolerance_keeps_lambda1_on_a_sticking_cycle(method):
    """At rtol 1e-2 the tangent tolerance would be 0.1 (10 rtol), and DP5's steps through a
    stick, at the edge of its stability region, let the tangent vector carry a growing parasitic
    component whose growth entered lambda1: 93 (DP5) and 46 (the switch, which took those DP5
    steps) instead of 0.001 on Fig. 7 over 2000 time units. The tangent tolerance is capped at
    ``control.TANGENT_TOL_MAX`` (1e-4), and lambda1 stays within a few standard errors of the
    tight run's (docs/defaults.md)."""
    T = 300.0
    ref = exponents_from_run(_run(FIG7, "switch", 1e-9, T)).values[0]
    loose = exponents_from_run(_run(FIG7, method, 1e-2, T)).values[0]
    assert abs(loose - ref) < 0.01, (method, loose, ref)
