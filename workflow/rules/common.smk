# Shared definitions of the workflow: the config, validated, and its plan (stickslip_core.plan:
# every scene resolved, its chunks and their content keys, the targets), which the rules call.
# No rules here (snakemake --lint wants functions and rules apart); the rules are thin calls of
# the `stickslip` CLI.
import shlex
from pathlib import Path

from snakemake.exceptions import WorkflowError
from snakemake.utils import min_version, validate

from stickslip_core import plan
from stickslip_core.atlas import quarantine_corrupt_chunks
from stickslip_core.errors import InputError

min_version("8.0")

ROOT = Path(workflow.main_snakefile).resolve().parent
ENV = "../envs/stickslip.yaml"   # the conda: of every rule (used only with --sdm conda)

# HDF5's file locks fail on many cluster file systems (Lustre, NFS, GPFS without flock: "unable
# to lock file, errno = 38"); no job needs them, since every chunk and atlas is written under a
# temporary name and renamed into place (stickslip_core.atlas), so they are off for every job.
#
# Every job's stickslip processes watch the process that started the job's shell (Snakemake, or
# its job step on a cluster node) and end once it is gone: a workflow killed with SIGKILL, or whose
# login session died, leaves no chunk computing on unseen, racing the rerun (stickslip_core.lifetime;
# bash's $HOSTNAME and $PPID, since a pid names a process on its own host only).
# The jobs run the `stickslip` (and `mpiexec`) of the environment whose Python runs Snakemake,
# found before PATH (plan.command_dir); with --sdm conda the rule's environment provides them.
PREFIX = 'set -euo pipefail; export HDF5_USE_FILE_LOCKING=FALSE; export STICKSLIP_OWNER="$HOSTNAME:$PPID"; '
if not workflow.deployment_settings.deployment_method:
    try:
        PREFIX += f"export PATH={shlex.quote(plan.command_dir('stickslip'))}:\"$PATH\"; "
    except InputError as exc:
        raise WorkflowError(str(exc)) from None
shell.prefix(PREFIX)


wildcard_constraints:
    scene="[A-Za-z0-9_+-]+",
    point="[A-Za-z0-9_+-]+",
    comparison="[A-Za-z0-9_+-]+",
    key="[0-9a-f]{20}",
    figure="|".join(plan.FIGURES),


validate(config, "../schemas/config.schema.yaml", set_default=False)

try:
    PLAN = plan.build(config, ROOT, validate_points=lambda doc: validate(doc, "../schemas/points.schema.yaml",
                                                                         set_default=False))
except InputError as exc:
    raise WorkflowError(f"config: {exc}") from None

RESULTS, LOGS, FORMATS = PLAN.results, PLAN.logs, PLAN.formats

# A chunk file truncated or altered after it was written (a full disk, a failing disk or file
# system) fails its content checksum. It is found here, read only (a dry run says what a run
# would do), and moved aside as KEY.nc.corrupt by the checkpoint `quarantine` before a merge
# that needs it, so that this very run computes it again (docs/reliability.md).
CORRUPT = PLAN.corrupt_chunks(log=print if workflow.output_settings.dryrun else None) \
    if workflow.is_main_process else set()


def scene_chunks(wildcards):
    """A scene's chunk files, once its corrupt ones are moved aside."""
    for key in PLAN.scene_chunks[wildcards.scene]:
        if key in CORRUPT:
            checkpoints.quarantine.get(key=key)
    return PLAN.scene_chunk_paths(wildcards.scene)


def quarantine(chunk, log):
    """Move a corrupt chunk aside (atlas.quarantine_corrupt_chunks), saying so here and in `log`."""
    with open(log, "w") as fh:

        def say(msg):
            print(msg)
            print(msg, file=fh)

        quarantine_corrupt_chunks([chunk], log=say)
