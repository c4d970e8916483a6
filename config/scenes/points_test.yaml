# One point figure with short times, for config/test.yaml (the tests): Fig. 10's point.
fig10_short:
  title: "Fig. 10's point (periodic orbit), short times"
  params: {gamma: 3, beta: 1, v0: 0.2, alpha0: 0.1, alpha1: 0.1, alpha2: 0.1, beta1: 0.1, beta2: 0.1, xi1: 1, xi2: 1}
  x0: {y1: 0, y1dot: 0, y2: 0, y2dot: 0}
  settings: {transient: 20, time: 50, n_history: 10, n_batches: 5}
