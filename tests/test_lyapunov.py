"""Lyapunov exponents against published spectra and the trace identity."""
import numpy as np
import pytest

from stickslip_core.batches import batch_stderr
from stickslip_core.lyapunov import kaplan_yorke, lyapunov_spectrum
from stickslip_core.point import compute_point
from stickslip_core.settings import Settings

LORENZ_WOLF = dict(sigma=16.0, r=40.0, b=4.0)


@pytest.fixture(scope="module")
def lorenz_spectrum():
    return lyapunov_spectrum("lorenz", LORENZ_WOLF, settings=Settings(method="dp5", transient=50, time=1000))


def test_lorenz_matches_wolf_1985(lorenz_spectrum):
    """Wolf, Swift, Swinney & Vastano (1985), Table 1 (the paper's own check): 1.37, 0.00, -22.37."""
    np.testing.assert_allclose(lorenz_spectrum.values, [1.37, 0.0, -22.37], atol=0.02)
    assert np.all(lorenz_spectrum.stderr < 0.02)


def test_lorenz_sum_equals_divergence(lorenz_spectrum):
    """Liouville: the sum of all exponents is the mean divergence, exactly -(sigma + 1 + b) for Lorenz."""
    assert lorenz_spectrum.divergence_mean == pytest.approx(-21.0, rel=1e-12)
    assert lorenz_spectrum.values.sum() == pytest.approx(-21.0, rel=1e-6)


def test_lorenz_kaplan_yorke(lorenz_spectrum):
    lam = lorenz_spectrum.values
    assert abs(lam[1]) < 5e-3          # within the zero band: counted as exactly 0
    assert lorenz_spectrum.kaplan_yorke == pytest.approx(2 + lam[0] / abs(lam[2]))
    assert lorenz_spectrum.kaplan_yorke == pytest.approx(2.06, abs=0.01)   # the paper: d_L = 2.06


def test_lorenz_classic_largest_exponent():
    """sigma=10, r=28, b=8/3: lambda1 = 0.9056 (Viswanath 1998)."""
    ex = lyapunov_spectrum("lorenz", dict(sigma=10.0, r=28.0, b=8 / 3), m=1,
                           settings=Settings(method="dp5", transient=50, time=2000))
    assert ex.values[0] == pytest.approx(0.9056, abs=0.02)


def test_harmonic_oscillator_exponents_are_zero():
    ex = lyapunov_spectrum("harmonic", settings=Settings(method="dp5", transient=0, time=1000, rtol=1e-10,
                                                         atol=1e-12))
    np.testing.assert_allclose(ex.values, 0.0, atol=2e-3)
    assert ex.values.sum() == pytest.approx(0.0, abs=1e-9)


def test_hyperrossler_two_positive_exponents():
    """Rossler (1979) hyperchaos: (0.112, 0.019, 0, -25.19) (Sprott 2003; Wolf et al. 1985). The most
    negative exponent converges slowly (stderr ~0.5 at T=1e4)."""
    ex = lyapunov_spectrum("hyperrossler", settings=Settings(method="dp5", transient=200, time=10000))
    assert ex.values[0] == pytest.approx(0.112, abs=0.02)
    assert ex.values[1] == pytest.approx(0.019, abs=0.01) and ex.values[1] > 0.005
    assert abs(ex.values[2]) < 5e-3
    assert ex.values[3] == pytest.approx(-25.19, abs=max(0.75, 3 * ex.stderr[3]))
    assert ex.values.sum() == pytest.approx(ex.divergence_mean, rel=1e-6)


FIG10 = dict(gamma=3, beta=1, v0=0.2, alpha0=0.1, alpha1=0.1, alpha2=0.1, beta1=0.1, beta2=0.1, xi1=1, xi2=1)


@pytest.mark.parametrize("method", ["dp5", "dop853", "auto"])
def test_sticking_sum_equals_divergence(method):
    """A sticking stick-slip case at eps=1e3: the tangent dynamics contract at ~600/s while a mass
    sticks, which is where a sparse re-orthonormalisation fails; the identity must hold to 1e-5 (for
    the averages: a confirmed cycle's exponents would be its Floquet exponents)."""
    r = compute_point("stickslip", FIG10, (0, 0, 0, 0), Settings(method=method, transient=20, time=60,
                                                                   exponents=4), confirm_cycles=False)
    assert r.status == "ok"
    assert min(r.stick_fraction) > 0.2          # it does stick
    assert r.exponents.sum() == pytest.approx(r.divergence_mean, rel=1e-5)
    assert r.divergence_mean < -100


def test_kaplan_yorke_cases():
    assert kaplan_yorke([-0.1, -0.2]) == 0.0
    assert kaplan_yorke([0.0, -1.0]) == pytest.approx(1.0)
    assert kaplan_yorke([0.5, 0.0, -1.0]) == pytest.approx(2.5)
    assert kaplan_yorke([0.2, 0.09, -0.1, -0.29]) == pytest.approx(3 + 0.19 / 0.29)   # the paper's Fig. 9 numbers
    assert np.isnan(kaplan_yorke([0.5, 0.1], complete=False))


def test_batch_stderr_of_iid_rates():
    rng = np.random.default_rng(3)
    times = np.full(1000, 2.0)
    logs = rng.normal(0.5 * 2.0, 1.0, 1000)      # rate 0.5, per-segment sd 1 -> rate sd 0.5
    se = batch_stderr(logs, times, 10)
    assert se == pytest.approx(0.5 / np.sqrt(1000), rel=0.5)


def test_kaplan_yorke_counts_a_zero_within_its_band():
    """A cycle's zero exponent estimated slightly negative still gives D = 1."""
    assert kaplan_yorke([-1e-5, -0.09, -2.0]) == 0.0
    assert kaplan_yorke([-1e-5, -0.09, -2.0], zero_band=[5e-3, 5e-3, 5e-3]) == pytest.approx(1.0)
    # only the exponent of the flow direction is snapped to zero, not every small one
    assert kaplan_yorke([1e-3, -2e-4, -0.2, -12.0], zero_band=[0.01, 0.01, 0.3, 1.0]) == pytest.approx(2.005)


def test_dop853_lorenz_spectrum_and_identity():
    """DOP853 with three tangent vectors: Wolf et al.'s spectrum and the trace identity, as DP5."""
    ex = lyapunov_spectrum("lorenz", LORENZ_WOLF, settings=Settings(method="dop853", transient=50, time=1000))
    np.testing.assert_allclose(ex.values, [1.37, 0.0, -22.37], atol=0.02)
    assert ex.values.sum() == pytest.approx(-21.0, rel=1e-6)
