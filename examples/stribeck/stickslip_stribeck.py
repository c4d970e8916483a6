"""The two-mass belt oscillator of stickslip with a Stribeck friction law, as a plugin system.

The equations are those of the package's ``stickslip`` model (Awrejcewicz & Olejnik 2003,
Eq. 7, printing errors fixed; docs/model.md) with its velocity-weakening law
1 / (1 + gamma |w|) replaced by the exponential Stribeck curve (Armstrong-Helouvry, Dupont &
Canudas de Wit 1994, Automatica 30(7):1083-1138, Eq. 4; used for this belt oscillator class by
Popp & Stelter 1990, Phil. Trans. R. Soc. A 332:89-105), in units of the static friction:

    f(w) = (2/pi) arctan(eps w) (mu_c + (1 - mu_c) exp(-|w| / v_s)),   w = y' - v0,

mu_c the Coulomb (kinetic) level as a fraction of the static one, v_s the Stribeck velocity;
eps smooths sgn(w) by arctan exactly as in ``stickslip``, so at w -> 0 the law reaches the same
static limits (1 for mass 1, beta for mass 2) and the same stick contraction rate.

    xi1 y1'' = -f(w1)      - alpha0 (y1' - y2') - alpha1 y1' - (1+beta1) y1 - beta2 y1^3 + y2
    xi2 y2'' = -beta f(w2) + alpha0 (y1' - y2') - alpha2 y2' - (1+beta1) y2 - beta2 y2^3 + y1

Written once as SymPy expressions: the package generates the Jacobian and second derivatives.
Registered by the entry point of this directory's pyproject.toml (``stribeck``), or named by
module path, ``stickslip_stribeck:SYSTEM``, with this directory on PYTHONPATH.
"""
import sympy as sp

from stickslip_core.systems.symbolic import symbolic_system

STATES = sp.symbols("y1 y1dot y2 y2dot", real=True)
PARAMS = sp.symbols("xi1 xi2 alpha0 alpha1 alpha2 beta beta1 beta2 mu_c v_s v0 eps", real=True)
y1, y1dot, y2, y2dot = STATES
xi1, xi2, alpha0, alpha1, alpha2, beta, beta1, beta2, mu_c, v_s, v0, eps = PARAMS


def friction(w):
    """The arctan-smoothed exponential Stribeck law, in units of the static friction."""
    return 2 / sp.pi * sp.atan(eps * w) * (mu_c + (1 - mu_c) * sp.exp(-sp.Abs(w) / v_s))


w1, w2 = y1dot - v0, y2dot - v0
coupling = alpha0 * (y1dot - y2dot)
RHS = [
    y1dot,
    (-friction(w1) - coupling - alpha1 * y1dot - (1 + beta1) * y1 - beta2 * y1**3 + y2) / xi1,
    y2dot,
    (-beta * friction(w2) + coupling - alpha2 * y2dot - (1 + beta1) * y2 - beta2 * y2**3 + y1) / xi2,
]

# The Fig. 12 / Fig. 28 family of the paper (docs/paper.md) with the Stribeck law, mu_c = v_s = 0.5:
# stick-slip, periodic or chaotic by xi2. (At the stickslip model's Fig. 9 point, v0 = 5, the
# law's slope there, (1 - mu_c) exp(-v0 / v_s) / v_s, is too small to destabilise steady slip.)
DEFAULTS = dict(xi1=0.1, xi2=0.7, alpha0=0.0045, alpha1=0.01, alpha2=0.19, beta=21.0, beta1=0.12, beta2=0.2,
                mu_c=0.5, v_s=0.5, v0=0.2, eps=1e3)

SYSTEM = symbolic_system(
    "stribeck", STATES, PARAMS, RHS, contacts=[w1, w2],
    defaults=DEFAULTS, x0=(-0.1, 0.0, 0.2, 0.0), section="y1dot=0:-",
    positive=("xi1", "xi2", "eps", "v_s"), nonnegative=("beta",), bounds={"mu_c": (0.0, 1.0)},
    summary="two-mass belt oscillator, arctan-smoothed exponential Stribeck friction",
    reference="Awrejcewicz & Olejnik 2003, IJBC 13(4), Eq. 7, with the Stribeck law of Armstrong-Helouvry, "
              "Dupont & Canudas de Wit 1994, Automatica 30(7):1083-1138 (Popp & Stelter 1990, "
              "Phil. Trans. R. Soc. A 332:89-105)")
