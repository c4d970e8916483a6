# The default laptop run (`make run`, or `snakemake --cores 2`): the bifurcation diagrams of
# Figs. 28, 12(a) and 12(b) and a 2-D chaos map of their family over xi2 x gamma, at eps = 1e3.
# About 3-4 minutes on 2 free cores (measured: config/README.md, "The default run"); figures in
# results/NAME/figures/.
# The scene files hold the paper's resolution; the grids here are coarser, for a laptop.
# config/README.md describes every key; config/paper.yaml is the full-resolution run.
results: results
logs: logs
mpi:
  launcher: mpiexec
  ranks: 2
chunk_size: 128
target_stderr: 0               # no fixed-error stop: each point averages until its regime is decided
formats: [png, pdf]
scenes:
  fig28:
    scene: config/scenes/fig28.yaml
    figures: [bifurcation, period_map]
    grid: {gamma: 201}                          # the paper's step, 0.001
    settings: {transient: 500, time: 500}
  fig12a:
    scene: config/scenes/fig12a.yaml
    figures: [bifurcation, period_map]
    grid: {xi2: 1001}                           # step 0.002
    settings: {transient: 500, time: 500}
  fig12b:
    scene: config/scenes/fig12b.yaml
    figures: [bifurcation, period_map]
    grid: {xi2: 201}                            # the paper's step, 0.001
    settings: {transient: 500, time: 500}
  chaos_xi2_gamma:
    scene: config/scenes/chaos_xi2_gamma.yaml
    figures: [chaos_map, regime_map, period_map]
    # 21 x 21 (step 0.1): holds Fig. 28's line xi2 = 0.7 from gamma 0.1 to 0.3.
    grid: {xi2: 21, gamma: 21}
    # each point averages from 200 up to 12800 time units, until its regime is decided (docs/regimes.md)
    settings: {transient: 300, time: 200, max_time: 12800, n_batches: 20}
    chunk_size: 21                              # one row of the map per chunk
