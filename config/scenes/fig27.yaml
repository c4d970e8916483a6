# Fig. 27: bifurcation diagram over gamma in (0.2, 0.4).
# Caption: beta=1, V0=3, alpha0=0.003, alpha1=0.05, alpha2=0, beta1=0.2, beta2=2.34, xi1=0.45,
# xi2=0.76; IC x1=1, x2=-2.32 (y1, y2), x1dot=-0.78, x2dot=3. eps = 1e3; step 0.001.
name: fig27
title: "Fig. 27: bifurcation diagram, gamma in (0.2, 0.4)"
system: stickslip
params: {beta: 1, v0: 3, alpha0: 0.003, alpha1: 0.05, alpha2: 0, beta1: 0.2, beta2: 2.34,
         xi1: 0.45, xi2: 0.76, eps: 1.0e3}
x0: {y1: 1.0, y1dot: -0.78, y2: -2.32, y2dot: 3.0}
sweep:
  - {param: gamma, linspace: [0.2, 0.4, 201]}
mode: fixed
needs: [poincare]
settings: {transient: 500, time: 2000, stop_when_periodic: true}
