"""The workflow on a real SLURM cluster: a one-node cluster on loopback (Debian's munge and
slurm-wlm, started by workflow/scripts/local_slurm.py), the tiny config (config/test.yaml)
through snakemake-executor-plugin-slurm with the repository's profile
(workflow/profiles/slurm), each chunk an MPI job started by `srun --mpi=pmi2`; the atlases
must equal a local run's bit for bit.

Where the machine cannot run the cluster (not root, no package registry, the plugin missing)
the test is skipped with the reason; in CI (CI=true) it must run, so it fails instead.
"""
import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "workflow" / "scripts"))
import local_slurm  # noqa: E402

TEST_CONFIG = ROOT / "config" / "test.yaml"
TINY = yaml.safe_load(TEST_CONFIG.read_text())
IN_CI = os.environ.get("CI", "").lower() == "true"

pytestmark = pytest.mark.timeout(900)


def unavailable(reason):
    if IN_CI:
        pytest.fail(f"CI must run the SLURM test, but: {reason}")
    pytest.skip(reason)


def _env(base=None):
    env = dict(os.environ if base is None else base)
    env["PATH"] = f"{Path(sys.executable).parent}{os.pathsep}{env.get('PATH', '')}"
    return env


def _cmd(workdir, *args):
    return [sys.executable, "-m", "snakemake", "-s", str(ROOT / "Snakefile"), "--directory", str(workdir),
            "--configfile", str(TEST_CONFIG), *map(str, args)]


def _run(cmd, env, timeout):
    """Run with a hard timeout: the whole process group is killed when it passes."""
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=env,
                            start_new_session=True)
    try:
        out, _ = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        out, _ = proc.communicate()
        return 124, out
    return proc.returncode, out


def test_profile_keeps_its_placeholders_and_mpi_settings():
    """The profile a user copies: the partition is a placeholder, each chunk is `tasks` MPI
    ranks of one CPU started by srun with PMI-2, HDF5 file locking off for the ranks."""
    prof = yaml.safe_load((ROOT / "workflow" / "profiles" / "slurm" / "config.yaml").read_text())
    assert prof["executor"] == "slurm"
    assert prof["default-resources"]["slurm_partition"].startswith("<")
    sweep = prof["set-resources"]["sweep"]
    assert sweep["mpi"].startswith("srun --mpi=pmi2") and "HDF5_USE_FILE_LOCKING=FALSE" in sweep["mpi"]
    assert sweep["cpus_per_task"] == 1 and sweep["tasks"] > 1


def test_tiny_config_on_a_loopback_slurm_cluster(tmp_path):
    try:
        import snakemake_executor_plugin_slurm  # noqa: F401
    except ImportError:
        unavailable("snakemake-executor-plugin-slurm is not installed")
    try:
        local_slurm.ensure_installed()
    except local_slurm.Unavailable as exc:
        unavailable(str(exc))

    # The atlases of a local run, to compare with.
    rc, out = _run(_cmd(tmp_path / "local", "--cores", "2", *_atlases()), _env(), 600)
    assert rc == 0, out[-4000:]

    prof = yaml.safe_load((ROOT / "workflow" / "profiles" / "slurm" / "config.yaml").read_text())
    prof["default-resources"].update(slurm_partition="debug", mem_mb_per_cpu=400, runtime=10)
    prof["set-resources"]["sweep"].update(tasks=2, mem_mb_per_cpu=400, runtime=10)
    prof["set-resources"]["merge"].update(mem_mb=800, runtime=10)
    # No slurmdbd: job status from squeue, which keeps finished jobs for MinJobAge (3600 s here).
    prof.update({"slurm-status-command": "squeue", "slurm-init-seconds-before-status-checks": 1,
                 "latency-wait": 5, "jobs": 8})
    profile = tmp_path / "profile"
    profile.mkdir()
    (profile / "config.yaml").write_text(yaml.safe_dump(prof, sort_keys=False))

    work = tmp_path / "slurm"
    cluster = local_slurm.LocalSlurm(tmp_path / "cluster", cpus=2, memory_mb=2000, partition="debug")
    try:
        try:
            cluster.start()
        except local_slurm.Unavailable as exc:
            unavailable(str(exc))
        rc, out = _run(_cmd(work, "--profile", profile), _env(cluster.env()), 480)
        logs = "" if rc == 0 else cluster.logs()
    finally:
        cluster.stop()
    slurm_logs = "".join(f"--- {p}\n{p.read_text(errors='replace')[-1500:]}\n"
                         for p in sorted((work / ".snakemake" / "slurm_logs").rglob("*.log"))) if rc else ""
    assert rc == 0, f"snakemake on SLURM exited {rc}:\n{out[-5000:]}\n{slurm_logs[-5000:]}\n{logs[-3000:]}"
    assert "SLURM jobid" in out or "SLURM job" in out, "the jobs did not go through SLURM:\n" + out[-3000:]

    from stickslip_core.atlas import differences
    for atlas in _atlases():
        assert differences(work / atlas, tmp_path / "local" / atlas) == [], atlas
    for name, entry in TINY["scenes"].items():
        for fig in entry["figures"]:
            assert (work / TINY["results"] / name / "figures" / f"{fig}.png").stat().st_size > 10_000
    # Each chunk ran on two ranks started by srun (the sweep's --expect-ranks checks the MPI
    # world size; the log says so).
    sweep_logs = sorted((work / TINY["logs"] / "sweep").glob("*.log"))
    assert sweep_logs and all("on 2 rank(s)" in p.read_text() for p in sweep_logs)


def _atlases():
    return [f"{TINY['results']}/{name}/atlas.nc" for name in TINY["scenes"]]
