# The paper's point figures (Awrejcewicz & Olejnik 2003, Figs. 3-11, 13-25): one parameter
# point each, computed by `stickslip point` with its figures (time history, phase portraits with
# the Poincare points, Poincare map, exponents' convergence) into results/NAME/.
# Validated by workflow/schemas/points.schema.yaml (fields of the scene schema).
#
# The captions write x1, x2 for the displacements y1, y2 and x1dot, x2dot for the velocities;
# the state here is (y1, y1dot, y2, y2dot). eps is never given in the paper: 1e3 (the systems'
# default) unless a figure varies it. Default settings: transient 500, time 2000, all four
# exponents. The exponents the captions print are the paper's claims, not targets (an
# autonomous flow off an equilibrium has one zero exponent; several printed spectra have none).
fig03:
  title: "Fig. 3: time history of y1, very short transient"
  params: {gamma: 3, beta: 1, v0: 0.2, alpha0: 0, alpha1: 0, alpha2: 0, beta1: 0.1, beta2: 0.1, xi1: 0.1, xi2: 0.1}
  x0: {y1: 0, y1dot: 0.2, y2: 0, y2dot: 0.2}
  note: "Symmetric parameters and a symmetric start: the orbit stays on the invariant subspace y1 = y2."
fig04:
  title: "Fig. 4: time history of y1 with a visible transient (parameters of Fig. 3)"
  params: {gamma: 3, beta: 1, v0: 0.2, alpha0: 0, alpha1: 0, alpha2: 0, beta1: 0.1, beta2: 0.1, xi1: 0.1, xi2: 0.1}
  x0: {y1: 1, y1dot: 0.2, y2: 1, y2dot: 0.2}
  settings: {transient: 0}
fig05:
  title: "Fig. 5: chaotic time history of y2 (the point of Figs. 9 and 14)"
  params: {gamma: 0.03, beta: 1, v0: 5, alpha0: 0.01, alpha1: 0, alpha2: 0.03, beta1: 1, beta2: 0.1, xi1: 1.12, xi2: 1}
  x0: {y1: 0.4, y1dot: -0.56, y2: -0.12, y2dot: 0.12}
fig06:
  title: "Fig. 6: phase plane of y1, periodic stick-slip"
  params: {gamma: 3, beta: 1, v0: 0.2, alpha0: 0, alpha1: 0, alpha2: 0, beta1: 0.1, beta2: 0.1, xi1: 0.5, xi2: 0.5}
  x0: {y1: 0, y1dot: 0.2, y2: 0, y2dot: 0.2}
fig07:
  title: "Fig. 7: phase plane of y2 during stick-slip chaos"
  params: {gamma: 3, beta: 0.5, v0: 0.2, alpha0: 0.1, alpha1: 0, alpha2: 0, beta1: 0.1, beta2: 0.1, xi1: 0.1, xi2: 0.1}
  x0: {y1: 0, y1dot: 0, y2: 0.12, y2dot: 0}
fig08_eps1e2:
  title: "Fig. 8: influence of eps on the periodic orbit, eps = 1e2"
  params: {gamma: 1, beta: 1, v0: 1, alpha0: 0.02, alpha1: 0.02, alpha2: 0.02, beta1: 0.1, beta2: 0.1, xi1: 0.1, xi2: 0.1, eps: 1.0e2}
  x0: {y1: 0, y1dot: 1, y2: 0, y2dot: 1}
  note: "The paper does not say which eps values it compares: 1e2, 1e3, 1e4."
fig08_eps1e3:
  title: "Fig. 8: influence of eps on the periodic orbit, eps = 1e3"
  params: {gamma: 1, beta: 1, v0: 1, alpha0: 0.02, alpha1: 0.02, alpha2: 0.02, beta1: 0.1, beta2: 0.1, xi1: 0.1, xi2: 0.1, eps: 1.0e3}
  x0: {y1: 0, y1dot: 1, y2: 0, y2dot: 1}
fig08_eps1e4:
  title: "Fig. 8: influence of eps on the periodic orbit, eps = 1e4"
  params: {gamma: 1, beta: 1, v0: 1, alpha0: 0.02, alpha1: 0.02, alpha2: 0.02, beta1: 0.1, beta2: 0.1, xi1: 0.1, xi2: 0.1, eps: 1.0e4}
  x0: {y1: 0, y1dot: 1, y2: 0, y2dot: 1}
fig09:
  title: "Fig. 9: Poincare map of y1, the paper's hyperchaotic point (exponents' convergence: Fig. 14)"
  params: {gamma: 0.03, beta: 1, v0: 5, alpha0: 0.01, alpha1: 0, alpha2: 0.03, beta1: 1, beta2: 0.1, xi1: 1.12, xi2: 1}
  x0: {y1: 0.4, y1dot: -0.56, y2: -0.12, y2dot: 0.12}
  note: "The paper prints exponents 0.20, 0.09, -0.10, -0.29 (d_L = 2.65): no zero exponent."
fig10:
  title: "Fig. 10: phase portrait and Poincare map of y1, periodic orbit"
  params: {gamma: 3, beta: 1, v0: 0.2, alpha0: 0.1, alpha1: 0.1, alpha2: 0.1, beta1: 0.1, beta2: 0.1, xi1: 1, xi2: 1}
  x0: {y1: 0, y1dot: 0, y2: 0, y2dot: 0}
  note: "Symmetric parameters and a symmetric start: the orbit stays on y1 = y2, where it may be transversally unstable."
fig11:
  title: "Fig. 11: Poincare map of y2, quasi-periodic orbit"
  params: {gamma: 3, beta: 1, v0: 0.2, alpha0: 0, alpha1: 0, alpha2: 0, beta1: 0.1, beta2: 0.1, xi1: 1, xi2: 1}
  x0: {y1: -0.1, y1dot: 0, y2: 0.2, y2dot: 0}
fig15:
  title: "Fig. 15: phase portrait and Poincare map of y1, chaotic (Fig. 16: y2 of the same point)"
  params: {gamma: 0.3, beta: 1.7, v0: 2.5, alpha0: 0, alpha1: 0.002, alpha2: 0.09, beta1: 0.1, beta2: 1.11, xi1: 1, xi2: 2.4}
  x0: {y1: -0.1, y1dot: 0, y2: 0.2, y2dot: 0}
  note: "The paper prints exponents 0.23, -0.01, -0.15, -0.28."
fig17:
  title: "Fig. 17: phase portrait and Poincare map of y2, periodic"
  params: {gamma: 3, beta: 0.04, v0: 0.2, alpha0: 0.1, alpha1: 0.03, alpha2: 0, beta1: 0.31, beta2: 0.1, xi1: 0.12, xi2: 2}
  x0: {y1: 0, y1dot: 0.7, y2: 0, y2dot: 0}
  note: "The paper prints exponents -0.01, -0.04, -0.19, -0.19: a periodic orbit has one zero exponent."
fig18:
  title: "Fig. 18: phase portrait and Poincare map of y1, chaotic (Figs. 19 and 21: y2 of the same point)"
  params: {gamma: 2.09, beta: 0.984, v0: 0.043, alpha0: 0.01, alpha1: 0, alpha2: 0.015, beta1: 0.31, beta2: 0.108, xi1: 0.07, xi2: 2.23}
  x0: {y1: 0, y1dot: 5, y2: 0, y2dot: -5}
  note: "The caption's initial condition is garbled in print; read as y1 = y2 = 0, y1dot = 5, y2dot = -5. Exponents printed: 0.48, -0.08, -1.42, -6.31."
fig20:
  title: "Fig. 20: phase portrait and Poincare map of y2, periodic"
  params: {gamma: 1, beta: 1, v0: 0.05, alpha0: 0.03, alpha1: 0.03, alpha2: 0.03, beta1: 0.1, beta2: 0.1, xi1: 0.12, xi2: 1}
  x0: {y1: 0.4, y1dot: -0.56, y2: -0.12, y2dot: 0.12}
  note: "The paper prints exponents -0.16, -0.17, -0.31, -0.33: a periodic orbit has one zero exponent."
fig22:
  title: "Figs. 22-23: phase portraits and Poincare maps, chaotic ('parameters as in Fig. 21', i.e. Fig. 18)"
  params: {gamma: 2.09, beta: 0.984, v0: 0.043, alpha0: 0.01, alpha1: 0, alpha2: 0.015, beta1: 0.31, beta2: 0.108, xi1: 0.07, xi2: 2.23}
  x0: {y1: 0, y1dot: 5, y2: 0, y2dot: -5}
  note: "The captions of Figs. 21-23 refer back to Fig. 18, yet Fig. 22 prints other exponents (0.36, 0.21, -0.42, -0.43): its own parameters seem lost in print. Computed with Fig. 18's."
fig24:
  title: "Fig. 24: phase portrait and Poincare map of y1, quasi-periodic (Fig. 25: y2)"
  params: {gamma: 0.03, beta: 0.77, v0: 0.2, alpha0: 0, alpha1: 0.01, alpha2: 0, beta1: 0.12, beta2: 0.2, xi1: 0.1, xi2: 0.7}
  x0: {y1: 0, y1dot: 0, y2: 0.2, y2dot: 0}
  note: "The paper prints exponents -0.00, -0.03, -0.20, -0.20."
