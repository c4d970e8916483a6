"""How a stickslip process ends: at once on Ctrl-C, and when the workflow that started it is gone.

Python turns SIGINT into a ``KeyboardInterrupt`` raised in the main thread at the next bytecode
boundary. In a pipeline of MPI ranks and Snakemake jobs that is not an end (docs/reliability.md,
with the process states that showed it):

* while the main thread is inside C the exception waits: a rank in a blocking MPI call
  (MPICH busy-polls) never raises it;
* raised inside a ctypes callback it is printed as "Exception ignored" and dropped: numba's
  compiler runs llvmlite's object-cache callback from LLVM, so a rank interrupted while it
  compiles its kernels computes on;
* where it is raised, the rank leaves through ``MPI_Finalize``, an orderly exit to the launcher,
  which then waits for the ranks still computing; hydra's ``mpiexec`` forwards the first Ctrl-C
  and waits (only a second one forces an abort), and Snakemake sends one SIGINT and waits for
  its jobs: the run hangs.

So a process started by an MPI launcher takes SIGINT's default action (the kernel ends it
wherever it is; the launcher sees a rank killed by a signal and ends the others, as for kill
-9), and a process outside one gets its ``KeyboardInterrupt`` with a deadline: should it still
run ``INTERRUPT_GRACE_S`` later (the exception dropped, or the main thread stuck in C), SIGALRM's
default action ends it. Neither leaves a file that looks complete: every chunk and atlas is
written under a temporary name and renamed when whole (``atlas.storage``).

A job whose workflow dies (Snakemake's main process killed, the login node's session gone) is
reparented and would compute on unseen, racing the rerun. With ``STICKSLIP_OWNER=HOST:PID`` in
its environment (the workflow exports its own) a stickslip process on HOST ends once process
PID is gone (``watch_owner``), checked by the same thread that watches a sweep's ranks
(``Watchdog``); on other hosts the variable is ignored (PIDs are per host).
"""
import os
import signal
import socket
import sys
import threading
from pathlib import Path

OWNER_VAR = "STICKSLIP_OWNER"
EXIT_OWNER_GONE = 129           # 128 + SIGHUP: the session that owned the process is gone
INTERRUPT_GRACE_S = 5.0         # after a Ctrl-C, the longest a process outside MPI may take to end

# Environment variables through which launchers state the world size they started, and that mark
# a process as started by one.
WORLD_SIZE_VARS = ("PMI_SIZE", "OMPI_COMM_WORLD_SIZE")
LAUNCHER_VARS = WORLD_SIZE_VARS + ("PMI_RANK", "PMIX_RANK", "OMPI_COMM_WORLD_RANK", "MPI_LOCALNRANKS",
                                   "SLURM_STEP_NUM_TASKS")


def under_launcher(env=None):
    """Whether the environment says an MPI launcher started this process."""
    env = os.environ if env is None else env
    return any(v in env for v in LAUNCHER_VARS)


def process_start(pid):
    """Start time of process ``pid`` (clock ticks since boot, from /proc/PID/stat), or None if
    it is gone or a zombie. Where /proc is missing: True while the process exists."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        if Path("/proc/self/stat").exists():
            return None
        try:
            os.kill(pid, 0)
        except ProcessLookupError:
            return None
        except PermissionError:
            pass
        return True
    fields = stat.rsplit(")", 1)[1].split()     # fields 3.. of proc(5): state first, starttime 22nd
    return None if fields[0] in ("Z", "X", "x") else fields[19]


class Watchdog:
    """A daemon thread that checks every ``interval`` seconds that the given processes, (label,
    pid, start time) as ``process_start`` gives it, still run, and calls ``on_lost(label, pid)``
    for the first that is gone (a recycled pid, with another start time, counts as gone). A
    thread, so that it acts while the main thread waits inside a call that releases the GIL (a
    blocking MPI call, a sleep); it cannot act while a numba kernel holds the GIL, at most one
    integration segment."""

    def __init__(self, processes, on_lost, interval=1.0, name="stickslip-watchdog"):
        self.peers, self.on_lost, self.interval = list(processes), on_lost, interval
        self.stop_event = threading.Event()
        self.lost = None
        self.thread = threading.Thread(target=self._run, name=name, daemon=True)

    def start(self):
        if self.peers:
            self.thread.start()
        return self

    def check(self):
        """(label, pid) of the first process that is gone, or None."""
        for label, pid, start in self.peers:
            if process_start(pid) != start:
                return label, pid
        return None

    def _run(self):
        while not self.stop_event.wait(self.interval):
            lost = self.check()
            if lost and not self.stop_event.is_set():
                self.lost = lost
                self.on_lost(*lost)
                return

    def stop(self):
        self.stop_event.set()
        if self.thread.is_alive() and self.thread is not threading.current_thread():
            self.thread.join()


def owner(env=None, host=None):
    """The pid that ``STICKSLIP_OWNER`` (HOST:PID) names on this host, else None (unset, another
    host's, or not of that form)."""
    env = os.environ if env is None else env
    where, _, pid = env.get(OWNER_VAR, "").rpartition(":")
    if not pid.isdigit() or where != (host or socket.gethostname()):
        return None
    return int(pid)


def _owner_gone(label, pid, stream=None):
    stream = stream or sys.stderr
    stream.write(f"stickslip: the process that started this one ({OWNER_VAR} pid {pid}) is gone; ending "
                 f"(files are written whole or not at all: run the workflow again to resume)\n")
    stream.flush()
    os._exit(EXIT_OWNER_GONE)     # no MPI_Finalize: a rank's launcher ends the other ranks


def watch_owner(env=None, interval=1.0, on_lost=None):
    """Start a ``Watchdog`` on the process that ``STICKSLIP_OWNER`` names, which ends this
    process (exit code ``EXIT_OWNER_GONE``) once it is gone; None where no owner is named here."""
    pid = owner(env)
    if pid is None:
        return None
    on_lost = on_lost or _owner_gone
    start = process_start(pid)
    if start is None:               # gone before this process got here
        on_lost("owner", pid)
        return None
    return Watchdog([("owner", pid, start)], on_lost, interval, name="stickslip-owner-watch").start()


class Interrupts:
    """SIGINT as this process should take it (see the module's docstring): under an MPI launcher
    its default action, at once; elsewhere ``KeyboardInterrupt`` with a deadline of
    ``grace`` seconds. A context manager: on leaving it the previous handlers come back and a
    deadline not reached is cancelled (the process may go on, as a test calling the CLI does),
    except under a launcher, where MPI_Finalize at exit must not be waited for either."""

    def __init__(self, grace=INTERRUPT_GRACE_S, env=None):
        self.grace, self.env = grace, env
        self.saved = None
        self.armed = False

    def _interrupted(self, signum, frame):
        signal.signal(signal.SIGINT, signal.SIG_DFL)         # a second Ctrl-C ends it at once
        signal.signal(signal.SIGALRM, signal.SIG_DFL)
        signal.setitimer(signal.ITIMER_REAL, self.grace)
        self.armed = True
        raise KeyboardInterrupt

    def __enter__(self):
        if threading.current_thread() is not threading.main_thread():
            return self                 # signal handlers belong to the main thread
        if under_launcher(self.env):
            signal.signal(signal.SIGINT, signal.SIG_DFL)
            return self
        self.saved = (signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGALRM))
        signal.signal(signal.SIGINT, self._interrupted)
        return self

    def __exit__(self, *exc):
        if self.saved is not None:
            if self.armed:
                signal.setitimer(signal.ITIMER_REAL, 0)
            signal.signal(signal.SIGINT, self.saved[0])
            signal.signal(signal.SIGALRM, self.saved[1])
            self.saved = None
        return False
