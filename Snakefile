# stickslip: bifurcation atlases of a two-degree-of-freedom stick-slip oscillator.
#
#   snakemake --cores 2                                  # config/config.yaml, the laptop run
#   snakemake --cores 2 --configfile config/test.yaml    # tiny grids, seconds
#   snakemake --profile workflow/profiles/slurm          # on a SLURM cluster (docs/clusters.md)
#
# scene (YAML) -> chunks (MPI sweeps, named by content hash) -> atlas -> figures.
# config/README.md describes the config; workflow/rules/ holds the rules.


# The default config, unless config files are named on the command line (--configfile): they
# then replace it rather than extend it (it would add the default scenes and their grid
# overrides to any other config). --config KEY=VALUE extends the config in use.
if not workflow.config_settings.configfiles:

    configfile: "config/config.yaml"


include: "workflow/rules/common.smk"
include: "workflow/rules/sweep.smk"
include: "workflow/rules/gather.smk"
include: "workflow/rules/render.smk"
include: "workflow/rules/continuation.smk"


rule all:
    input:
        PLAN.targets(),
    default_target: True
