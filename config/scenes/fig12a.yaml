# Fig. 12(a) of Awrejcewicz & Olejnik (2003): bifurcation diagram over xi2 in (0.1, 2.1).
# Caption: gamma=2.03, beta=21, V0=0.2, alpha0=0.0045, alpha1=0.01, alpha2=0.19, beta1=0.12,
# beta2=0.2; IC x1=-0.1, x2=0.2 (y1, y2), velocities 0. xi1 is not given: 0.1 as in Fig. 28.
# eps is never given in the paper: 1e3. The paper's resolution: step 0.001 (2001 values).
name: fig12a
title: "Fig. 12(a): bifurcation diagram, xi2 in (0.1, 2.1)"
system: stickslip
params: {xi1: 0.1, gamma: 2.03, beta: 21, v0: 0.2, alpha0: 0.0045, alpha1: 0.01, alpha2: 0.19,
         beta1: 0.12, beta2: 0.2, eps: 1.0e3}
x0: {y1: -0.1, y1dot: 0.0, y2: 0.2, y2dot: 0.0}
sweep:
  - {param: xi2, linspace: [0.1, 2.1, 2001]}
mode: fixed
needs: [poincare]
settings: {transient: 500, time: 2000, stop_when_periodic: true}
