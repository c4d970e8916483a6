# The Fig. 12(a) family of the paper (docs/paper.md) with the Stribeck friction law of the plugin
# system in stickslip_stribeck.py: a bifurcation diagram over xi2 in (0.1, 2.1). The scene names
# the system by module path, so this directory must be importable (PYTHONPATH, or
# `pip install -e examples/stribeck`, which also registers the entry point name `stribeck`).
name: stribeck_xi2
title: "Stribeck friction (mu_c = 0.5, v_s = 0.5): bifurcation diagram, xi2 in (0.1, 2.1)"
system: stickslip_stribeck:SYSTEM
params: {xi1: 0.1, beta: 21, v0: 0.2, alpha0: 0.0045, alpha1: 0.01, alpha2: 0.19,
         beta1: 0.12, beta2: 0.2, mu_c: 0.5, v_s: 0.5, eps: 1.0e3}
x0: {y1: -0.1, y1dot: 0.0, y2: 0.2, y2dot: 0.0}
sweep:
  - {param: xi2, linspace: [0.1, 2.1, 201]}
mode: fixed
needs: [poincare]
settings: {transient: 500, time: 2000, stop_when_periodic: true}
