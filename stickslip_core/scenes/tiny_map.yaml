# A tiny two-parameter map of the stick-slip oscillator for tests and the docs: the Fig. 9
# point of the paper (the stickslip defaults) at eps = 1e2, over xi2 x gamma, short times.
# Periodic, chaotic, an equilibrium and a few undetermined points; about a second on one core.
name: tiny_map
title: "Tiny xi2 x gamma map of the stick-slip oscillator (eps = 1e2, short times)"
system: stickslip
params: {eps: 100.0}
x0: [0.4, -0.56, -0.12, 0.12]
sweep:
  - {param: xi2, linspace: [0.8, 1.6, 5]}
  - {param: gamma, logspace: [0.03, 3.0, 5]}
mode: fixed
needs: [regime, lambda_max, poincare, stick_fraction]
settings:
  method: dp5
  rtol: 1.0e-7
  atol: 1.0e-9
  transient: 50
  time: 150
  max_time: 2400          # the regime rule averages on, doubling, until each label is decided
  n_history: 20
  max_poincare: 64
