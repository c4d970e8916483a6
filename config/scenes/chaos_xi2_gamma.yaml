# A 2-D chaos map of the Fig. 12 / Fig. 28 family over xi2 x gamma, over the union of their
# ranges: Fig. 12(a) is the line gamma = 2.03, xi2 in (0.1, 2.1); Fig. 28 the line xi2 = 0.7,
# gamma in (0.1, 0.3). Both lie on this grid (step 0.01 on both axes). Fixed: beta=21, V0=0.2,
# alpha0=0.0045, alpha1=0.01, alpha2=0.19, beta1=0.12, beta2=0.2, xi1=0.1, eps=1e3;
# IC y1=-0.1, y2=0.2, velocities 0.
name: chaos_xi2_gamma
title: "Chaos map of the Fig. 12/28 family over xi2 x gamma"
system: stickslip
params: {xi1: 0.1, beta: 21, v0: 0.2, alpha0: 0.0045, alpha1: 0.01, alpha2: 0.19, beta1: 0.12,
         beta2: 0.2, eps: 1.0e3}
x0: {y1: -0.1, y1dot: 0.0, y2: 0.2, y2dot: 0.0}
sweep:
  - {param: xi2, linspace: [0.1, 2.1, 201]}
  - {param: gamma, linspace: [0.1, 2.1, 201]}
mode: fixed
needs: [lambda_max, regime]
settings: {transient: 500, time: 200, max_time: 12800, n_batches: 20}
