# Fig. 28: bifurcation diagram over gamma in (0.1, 0.3).
# Caption: beta=21, V0=0.2, alpha0=0.0045, alpha1=0.01, alpha2=0.19, beta1=0.12, beta2=0.2,
# xi1=0.1, xi2=0.7; IC x1=-0.1, x2=0.2 (y1, y2), velocities 0. eps = 1e3; step 0.001.
name: fig28
title: "Fig. 28: bifurcation diagram, gamma in (0.1, 0.3)"
system: stickslip
params: {beta: 21, v0: 0.2, alpha0: 0.0045, alpha1: 0.01, alpha2: 0.19, beta1: 0.12, beta2: 0.2,
         xi1: 0.1, xi2: 0.7, eps: 1.0e3}
x0: {y1: -0.1, y1dot: 0.0, y2: 0.2, y2dot: 0.0}
sweep:
  - {param: gamma, linspace: [0.1, 0.3, 201]}
mode: fixed
needs: [poincare]
settings: {transient: 500, time: 2000, stop_when_periodic: true}
