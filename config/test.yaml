# Tiny grids for the tests and a quick check of an installation: seconds on 2 cores.
#   snakemake --cores 2 --configfile config/test.yaml
results: results/test
logs: logs/test
mpi: {launcher: mpiexec, ranks: 2}
chunk_size: 2
target_stderr: 0.05
formats: [png]
scenes:
  fig28:
    scene: config/scenes/fig28.yaml
    figures: [bifurcation, period_map]
    grid: {gamma: 4}
    settings: {transient: 20, time: 40, n_history: 10, n_batches: 5}
  chaos_map:
    scene: config/scenes/chaos_xi2_gamma.yaml
    figures: [chaos_map, regime_map]
    grid: {xi2: [0.5, 1.5, 3], gamma: [0.2, 2.0, 3]}
    settings: {transient: 20, time: 40, n_history: 10, n_batches: 5}
    chunk_size: 9
points_file: config/scenes/points_test.yaml
points: [fig10_short]
