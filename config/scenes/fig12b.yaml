# Fig. 12(b): the enlargement of Fig. 12(a) around the crisis near xi2 = 1.22, xi2 in (1.1, 1.3).
# Parameters and IC as fig12a (xi1 = 0.1, eps = 1e3); step 0.001 (201 values).
name: fig12b
title: "Fig. 12(b): bifurcation diagram, xi2 in (1.1, 1.3)"
system: stickslip
params: {xi1: 0.1, gamma: 2.03, beta: 21, v0: 0.2, alpha0: 0.0045, alpha1: 0.01, alpha2: 0.19,
         beta1: 0.12, beta2: 0.2, eps: 1.0e3}
x0: {y1: -0.1, y1dot: 0.0, y2: 0.2, y2dot: 0.0}
sweep:
  - {param: xi2, linspace: [1.1, 1.3, 201]}
mode: fixed
needs: [poincare]
settings: {transient: 500, time: 2000, stop_when_periodic: true}
