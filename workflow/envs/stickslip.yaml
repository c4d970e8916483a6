# The software of every rule, for `snakemake --sdm conda` (not needed when the workflow runs in
# the project's venv, as `make run` does): the package from this checkout and an MPI. On a
# cluster, prefer the system MPI (docs/clusters.md).
channels:
  - conda-forge
  - nodefaults
dependencies:
  - python=3.11
  - pip
  - mpich
  - mpi4py
  - pip:
      - -e ../..
