# A small atlas of the Stribeck plugin system through the workflow: the bifurcation diagram over
# xi2 and a period map, 12 points at eps = 100. From the repository root:
#
#   export PYTHONPATH=$PWD/examples/stribeck PATH=$PWD/.venv/bin:$PATH
#   snakemake --cores 2 --configfile examples/stribeck/config.yaml
#
# (docs/systems.md). The figures land in results/stribeck/stribeck_xi2/figures/.
results: results/stribeck
logs: logs/stribeck
mpi: {launcher: mpiexec, ranks: 2}
chunk_size: 6
formats: [png]
scenes:
  stribeck_xi2:
    scene: examples/stribeck/scene.yaml
    figures: [bifurcation, period_map]
    grid: {xi2: [0.1, 2.1, 12]}
    params: {eps: 100}
    settings: {transient: 100, time: 200, n_history: 10, n_batches: 5}
