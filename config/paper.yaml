# The paper's scenes at the scene files' resolution (step 0.001 on the bifurcation diagrams,
# 201 x 201 on the chaos map), every atlas figure, and the point figures: a cluster run,
#   snakemake --profile workflow/profiles/slurm --configfile config/paper.yaml
# (tens of thousands of CPU hours' worth of points on the chaos map; see docs/clusters.md).
results: results
logs: logs
mpi:
  launcher: mpiexec          # the SLURM profile replaces it by srun --mpi=pmi2
  ranks: 16
chunk_size: 1024            # docs/clusters.md, "Chunk size"
target_stderr: 0            # each point averages until its regime is decided (settings.max_time)
formats: [png, pdf]
scenes:
  fig12a:
    scene: config/scenes/fig12a.yaml
    figures: [bifurcation, period_map]
  fig12b:
    scene: config/scenes/fig12b.yaml
    figures: [bifurcation, period_map]
  fig27:
    scene: config/scenes/fig27.yaml
    figures: [bifurcation, period_map]
  fig28:
    scene: config/scenes/fig28.yaml
    figures: [bifurcation, period_map]
  chaos_xi2_gamma:
    scene: config/scenes/chaos_xi2_gamma.yaml
    figures: [chaos_map, regime_map, period_map]
points: [fig03, fig04, fig05, fig06, fig07, fig08_eps1e2, fig08_eps1e3, fig08_eps1e4, fig09, fig10,
         fig11, fig15, fig17, fig18, fig20, fig22, fig24]
