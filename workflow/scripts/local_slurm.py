"""A one-node SLURM cluster on loopback, for testing the workflow's SLURM profile for real.

Starts ``munged``, ``slurmctld`` and ``slurmd`` (Debian's ``munge`` and ``slurm-wlm``) in the
foreground as child processes, with every file (key, sockets, state, spool, logs, slurm.conf)
in one private directory, and stops them by their PIDs. No accounting daemon: job status must
be queried with ``squeue``, so MinJobAge is large enough that finished jobs stay visible.

The configuration is also linked at the default path ``/etc/slurm/slurm.conf`` while the cluster
runs (and only where no file is there): snakemake-executor-plugin-slurm's job step strips every
``SLURM_*`` variable but a few job ids from the environment of the command it runs, SLURM_CONF
included, so an ``srun`` inside a job finds the configuration only at the default path, as on a
real cluster.

    python workflow/scripts/local_slurm.py install        # apt-get update + install (root)
    python workflow/scripts/local_slurm.py run DIR -- CMD  # start, run CMD with SLURM_CONF set, stop

From Python::

    with LocalSlurm(tmpdir) as cluster:
        subprocess.run(cmd, env=cluster.env())
"""
import os
import shutil
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

DAEMONS = ("munged", "slurmctld", "slurmd")
SYSTEM_CONF = Path("/etc/slurm/slurm.conf")
CLIENTS = ("sbatch", "srun", "squeue", "sinfo", "scontrol", "scancel")
PACKAGES = ("slurm-wlm", "munge")


class Unavailable(RuntimeError):
    """The machine cannot run a local SLURM cluster (not root, no package registry, ...)."""


def missing_programs():
    return [p for p in DAEMONS + CLIENTS if shutil.which(p) is None
            and not os.path.exists(f"/usr/sbin/{p}")]


def ensure_installed(timeout=600):
    """Install slurm-wlm and munge with apt-get where they are missing; raise ``Unavailable``
    with the reason where that cannot be done on this machine."""
    if not missing_programs():
        return
    if os.geteuid() != 0:
        raise Unavailable(f"missing {', '.join(missing_programs())} and not root: cannot apt-get install")
    if shutil.which("apt-get") is None:
        raise Unavailable("missing SLURM programs and no apt-get on this machine")
    env = dict(os.environ, DEBIAN_FRONTEND="noninteractive")
    try:
        upd = subprocess.run(["apt-get", "update", "-qq"], env=env, capture_output=True, text=True,
                             timeout=timeout)
        if upd.returncode != 0:
            raise Unavailable(f"apt-get update failed: {upd.stderr.strip()[-300:]}")
        inst = subprocess.run(["apt-get", "install", "-y", "-qq", "--no-install-recommends", *PACKAGES],
                              env=env, capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired as exc:
        raise Unavailable(f"{exc.cmd[0]} timed out after {timeout} s (no package registry?)") from None
    if inst.returncode != 0:
        raise Unavailable(f"apt-get install {' '.join(PACKAGES)} failed: {inst.stderr.strip()[-300:]}")
    if missing_programs():
        raise Unavailable(f"still missing after install: {', '.join(missing_programs())}")


def _free_port():
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _which(name):
    return shutil.which(name) or f"/usr/sbin/{name}"


SLURM_CONF = """\
# One node on loopback, no accounting; written by workflow/scripts/local_slurm.py
ClusterName=stickslip-local
SlurmctldHost={host}(127.0.0.1)
SlurmctldPort={ctld_port}
SlurmdPort={slurmd_port}
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket={munge_socket}
CredType=cred/munge
StateSaveLocation={dir}/state
SlurmdSpoolDir={dir}/spool
SlurmctldPidFile={dir}/slurmctld.pid
SlurmdPidFile={dir}/slurmd.pid
SlurmctldLogFile={dir}/slurmctld.log
SlurmdLogFile={dir}/slurmd.log
SlurmdParameters=config_overrides
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
MpiDefault=pmi2
SchedulerType=sched/builtin
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
ReturnToService=2
# No slurmdbd: finished jobs must stay in squeue's view until the workflow has seen them.
MinJobAge=3600
# Job ids unique across restarts of this cluster: MPICH names its shared-memory segments after
# the PMI job id, and a segment left in /dev/shm by a killed step poisons a later step with the
# same id (MPI_Init fails, "Message truncated").
FirstJobId={first_job_id}
AccountingStorageType=accounting_storage/none
JobAcctGatherType=jobacct_gather/none
JobCompType=jobcomp/none
MailProg=/bin/true
NodeName={node} NodeAddr=127.0.0.1 NodeHostname={host} CPUs={cpus} RealMemory={memory} State=UNKNOWN
PartitionName={partition} Nodes={node} Default=YES MaxTime=INFINITE State=UP
"""


class LocalSlurm:
    """munged + slurmctld + slurmd on loopback, all state under ``directory``."""

    def __init__(self, directory, cpus=2, memory_mb=4000, partition="debug", node="stickslip0"):
        self.dir = Path(directory).resolve()
        self.cpus, self.memory_mb, self.partition, self.node = cpus, memory_mb, partition, node
        self.procs = {}
        self.linked_system_conf = False
        self.conf = self.dir / "slurm.conf"
        self.munge_socket = self.dir / "munge" / "munge.socket"

    def env(self, base=None):
        env = dict(os.environ if base is None else base)
        env["SLURM_CONF"] = str(self.conf)
        return env

    # -- bring-up -------------------------------------------------------------------------
    def start(self, timeout=60):
        ensure_installed()
        for sub in ("munge", "state", "spool"):
            (self.dir / sub).mkdir(parents=True, exist_ok=True)
        os.chmod(self.dir / "munge", 0o700)
        key = self.dir / "munge" / "munge.key"
        key.write_bytes(os.urandom(1024))
        os.chmod(key, 0o600)
        self._spawn("munged", [_which("munged"), "--foreground", "--force", f"--socket={self.munge_socket}",
                               f"--key-file={key}", f"--pid-file={self.dir / 'munge' / 'munged.pid'}",
                               f"--log-file={self.dir / 'munge' / 'munged.log'}",
                               f"--seed-file={self.dir / 'munge' / 'munged.seed'}"])
        self._wait(lambda: self.munge_socket.exists(), timeout, "munged socket")
        host = socket.gethostname().split(".")[0]
        self.conf.write_text(SLURM_CONF.format(host=host, ctld_port=_free_port(), slurmd_port=_free_port(),
                                               munge_socket=self.munge_socket, dir=self.dir, cpus=self.cpus,
                                               memory=self.memory_mb, node=self.node, partition=self.partition,
                                               first_job_id=1000 + int.from_bytes(os.urandom(3), "little")))
        self._link_system_conf()
        self._spawn("slurmctld", [_which("slurmctld"), "-D", "-c", "-f", str(self.conf)])
        self._wait(lambda: self._query(["scontrol", "ping"]).find("UP") >= 0, timeout, "slurmctld")
        self._spawn("slurmd", [_which("slurmd"), "-D", "-f", str(self.conf), "-N", self.node])
        self._wait(lambda: self._query(["sinfo", "-h", "-N", "-o", "%T"]).strip().rstrip("*")
                   in ("idle", "mixed", "allocated"), timeout, "slurmd (node idle)")
        return self

    def _link_system_conf(self):
        if SYSTEM_CONF.is_symlink() and not SYSTEM_CONF.exists():
            SYSTEM_CONF.unlink()               # dangling link left by a run that was killed
        if SYSTEM_CONF.exists() or SYSTEM_CONF.is_symlink():
            raise Unavailable(f"{SYSTEM_CONF} exists (a SLURM installation of this machine); "
                              "the loopback test cluster will not replace it")
        try:
            SYSTEM_CONF.parent.mkdir(parents=True, exist_ok=True)
            SYSTEM_CONF.symlink_to(self.conf)
        except OSError as exc:
            raise Unavailable(f"cannot link {SYSTEM_CONF}: {exc}") from None
        self.linked_system_conf = True

    def _spawn(self, name, cmd):
        log = open(self.dir / f"{name}.out", "wb")
        self.procs[name] = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT, env=self.env(),
                                            start_new_session=True)
        log.close()

    def _query(self, cmd):
        try:
            return subprocess.run(cmd, env=self.env(), capture_output=True, text=True, timeout=10).stdout
        except subprocess.TimeoutExpired:
            return ""

    def _wait(self, ready, timeout, what):
        t_end = time.monotonic() + timeout
        while time.monotonic() < t_end:
            for name, proc in self.procs.items():
                if proc.poll() is not None:
                    raise RuntimeError(f"{name} exited with {proc.returncode} while waiting for {what}:\n"
                                       + self.logs(name))
            if ready():
                return
            time.sleep(0.3)
        raise RuntimeError(f"timed out after {timeout} s waiting for {what}:\n" + self.logs())

    def logs(self, *names, tail=2000):
        out = []
        for f in sorted(self.dir.glob("*.out")) + sorted(self.dir.glob("*.log")) + [self.dir / "munge" / "munged.log"]:
            if names and not any(f.name.startswith(n) for n in names):
                continue
            if f.exists():
                out.append(f"--- {f.name}\n{f.read_text(errors='replace')[-tail:]}")
        return "\n".join(out)

    # -- tear-down ------------------------------------------------------------------------
    def stop(self, grace=10):
        """Cancel remaining jobs, then SIGTERM each daemon by its PID (SIGKILL after ``grace`` s),
        in the reverse of the start order; unlink the configuration's default-path link."""
        if "slurmctld" in self.procs and self.procs["slurmctld"].poll() is None:
            # Jobs left by a failed run: cancel them and let slurmd end their steps, so that no
            # slurmstepd outlives the cluster.
            self._query(["scancel", "--partition", self.partition])
            t_end = time.monotonic() + grace
            while time.monotonic() < t_end and self._query(["squeue", "-h", "-t", "R,CG,PD", "-o", "%i"]).strip():
                time.sleep(0.5)
        for name in reversed(list(self.procs)):
            proc = self.procs[name]
            if proc.poll() is None:
                proc.send_signal(signal.SIGTERM)
                try:
                    proc.wait(grace)
                except subprocess.TimeoutExpired:
                    proc.kill()
                    proc.wait(grace)
        self.procs.clear()
        if self.linked_system_conf and SYSTEM_CONF.is_symlink() and os.readlink(SYSTEM_CONF) == str(self.conf):
            SYSTEM_CONF.unlink()
        self.linked_system_conf = False

    def __enter__(self):
        try:
            return self.start()
        except BaseException:
            self.stop()
            raise

    def __exit__(self, *exc):
        self.stop()


def main(argv=None):
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv[:1] == ["install"]:
        ensure_installed()
        return 0
    if argv[:1] == ["run"] and len(argv) >= 4 and argv[2] == "--":
        with LocalSlurm(argv[1]) as cluster:
            return subprocess.run(argv[3:], env=cluster.env()).returncode
    print(__doc__, file=sys.stderr)
    return 2


if __name__ == "__main__":
    sys.exit(main())
