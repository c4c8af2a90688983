"""A real single-node SLURM cluster on localhost, started and stopped by the tests.

MariaDB (the accounting database), munge (authentication), slurmdbd (accounting, so that sacct
works as on a site cluster), slurmctld and slurmd, all as root, with every file (configuration,
state, spool, logs, database) under one temporary folder and on free local ports; nothing is left
running after :meth:`LocalSlurm.stop`. Two runtime paths are SLURM's defaults, because some of
its clients ignore the settings: sacctmgr and sacct use munge's default socket whatever
``AuthInfo`` says, so munged listens there (a munged already running on the machine is used
instead); and the executor plugin's job steps drop ``SLURM_CONF`` before calling srun, so the
cluster runs configless (slurmd fetches the configuration from slurmctld and links it at
/run/slurm/conf, where srun looks), as many site clusters do. Both are removed by :meth:`stop`. The cluster has one node with this machine's cores and
most of its memory, and one partition. SLURM's commands find it through ``SLURM_CONF``
(:attr:`LocalSlurm.env`).

Needs the Debian packages ``slurm-wlm``, ``slurmdbd``, ``munge`` and ``mariadb-server`` and root
(:func:`missing`).
"""

from __future__ import annotations

import ctypes
import os
import shutil
import signal
import socket
import subprocess
import time
from pathlib import Path

PROGRAMS = ("slurmctld", "slurmd", "slurmdbd", "munged", "mariadbd", "mariadb-install-db", "sbatch", "sacct", "sacctmgr")
INSTALL = "apt-get install slurm-wlm slurmdbd munge mariadb-server (as root)"
CLUSTER, ACCOUNT, PARTITION = "pysegtest", "pysegregate", "debug"
MUNGE_SOCKET = Path("/run/munge/munge.socket.2")
CONFIGLESS = Path("/run/slurm/conf")


def missing() -> str | None:
    """Why a local cluster cannot start here (None if it can)."""
    absent = [p for p in PROGRAMS if shutil.which(p) is None and not Path("/usr/sbin", p).exists()]
    if absent:
        return f"SLURM test skipped: {', '.join(absent)} not installed; {INSTALL}"
    if os.geteuid() != 0:
        return "SLURM test skipped: the local cluster runs its daemons as root"
    return None


def _program(name: str) -> str:
    return shutil.which(name) or str(Path("/usr/sbin", name))


def _die_with_parent() -> None:
    """In the child before exec: SIGTERM when the process that started it dies (a killed test
    run leaves no daemon behind; Linux prctl PR_SET_PDEATHSIG)."""
    ctypes.CDLL(None).prctl(1, signal.SIGTERM)


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _memory_mb() -> int:
    with open("/proc/meminfo") as meminfo:
        total_kb = next(int(line.split()[1]) for line in meminfo if line.startswith("MemTotal"))
    return int(0.8 * total_kb / 1024)


class LocalSlurm:
    """Start the cluster in ``root`` (a fresh folder); :meth:`stop` ends every daemon."""

    def __init__(self, root: Path):
        self.root = Path(root)
        self.processes: list[subprocess.Popen] = []
        self.own_munge = False
        self.cpus = os.cpu_count() or 1
        self.node = socket.gethostname().split(".")[0]
        self.ports = {name: _free_port() for name in ("db", "dbd", "ctld", "d")}
        self.conf = self.root / "etc" / "slurm.conf"
        self.env = {**os.environ, "SLURM_CONF": str(self.conf)}

    # --- the pieces, in start order ---------------------------------------------------------------

    def _database(self) -> None:
        data = self.root / "db"
        subprocess.run([_program("mariadb-install-db"), "--user=root", f"--datadir={data}",
                        "--auth-root-authentication-method=normal", "--skip-test-db"],
                       check=True, capture_output=True)
        self._daemon([_program("mariadbd"), "--no-defaults", "--user=root", f"--datadir={data}",
                      f"--socket={self.root / 'mysql.sock'}", "--bind-address=127.0.0.1",
                      f"--port={self.ports['db']}", f"--pid-file={self.root / 'mysql.pid'}",
                      f"--log-error={self.root / 'log' / 'mariadb.log'}"], "mariadb")
        self._wait(lambda: (self.root / "mysql.sock").exists(), "MariaDB")
        sql = ("CREATE USER 'slurm'@'127.0.0.1' IDENTIFIED BY 'slurm'; "
               "GRANT ALL ON slurm_acct_db.* TO 'slurm'@'127.0.0.1'; FLUSH PRIVILEGES;")
        for _ in range(50):
            done = subprocess.run(["mariadb", f"--socket={self.root / 'mysql.sock'}", "-uroot", "-e", sql],
                                  capture_output=True, text=True)
            if done.returncode == 0:
                return
            time.sleep(0.2)
        raise RuntimeError(f"MariaDB did not take the slurm user: {done.stderr}")

    def _munge(self) -> None:
        if MUNGE_SOCKET.exists() and subprocess.run("munge -n | unmunge", shell=True, capture_output=True).returncode == 0:
            return  # the machine's munged
        MUNGE_SOCKET.unlink(missing_ok=True)
        MUNGE_SOCKET.parent.mkdir(parents=True, exist_ok=True)
        self.own_munge = True
        key = self.root / "etc" / "munge.key"
        key.write_bytes(os.urandom(1024))
        key.chmod(0o400)
        self._daemon([_program("munged"), "--foreground", "--force", f"--key-file={key}",
                      f"--socket={MUNGE_SOCKET}", f"--pid-file={self.root / 'munged.pid'}",
                      f"--seed-file={self.root / 'munged.seed'}", f"--log-file={self.root / 'log' / 'munged.log'}"],
                     "munged")
        self._wait(lambda: MUNGE_SOCKET.exists(), "munged")

    def _write_config(self) -> None:
        log, auth = self.root / "log", f"AuthType=auth/munge\nAuthInfo=socket={MUNGE_SOCKET}\n"
        dbd = self.root / "etc" / "slurmdbd.conf"
        dbd.write_text(
            f"{auth}DbdHost=localhost\nDbdPort={self.ports['dbd']}\nSlurmUser=root\n"
            f"StorageType=accounting_storage/mysql\nStorageHost=127.0.0.1\nStoragePort={self.ports['db']}\n"
            f"StorageUser=slurm\nStoragePass=slurm\nStorageLoc=slurm_acct_db\n"
            f"LogFile={log / 'slurmdbd.log'}\nPidFile={self.root / 'slurmdbd.pid'}\n")
        dbd.chmod(0o600)
        self.conf.write_text(
            f"ClusterName={CLUSTER}\nSlurmctldHost={self.node}(127.0.0.1)\n{auth}"
            f"SlurmUser=root\nSlurmdUser=root\nSlurmctldPort={self.ports['ctld']}\nSlurmdPort={self.ports['d']}\n"
            f"StateSaveLocation={self.root / 'state'}\nSlurmdSpoolDir={self.root / 'spool' / '%n'}\n"
            f"SlurmctldPidFile={self.root / 'slurmctld.pid'}\nSlurmdPidFile={self.root / 'slurmd.pid'}\n"
            f"SlurmctldLogFile={log / 'slurmctld.log'}\nSlurmdLogFile={log / 'slurmd.log'}\n"
            "ProctrackType=proctrack/linuxproc\nTaskPlugin=task/none\nMpiDefault=none\n"
            "SelectType=select/cons_tres\nSelectTypeParameters=CR_Core_Memory\nSchedulerType=sched/backfill\n"
            "SlurmctldParameters=enable_configless\nReturnToService=2\nMinJobAge=600\nKillWait=5\nInactiveLimit=0\nJobAcctGatherType=jobacct_gather/linux\n"
            "JobAcctGatherFrequency=5\nAccountingStorageType=accounting_storage/slurmdbd\n"
            f"AccountingStorageHost=localhost\nAccountingStoragePort={self.ports['dbd']}\n"
            "AccountingStorageEnforce=associations\nAccountingStoreFlags=job_comment\n"
            f"NodeName={self.node} NodeAddr=127.0.0.1 CPUs={self.cpus} RealMemory={_memory_mb()} State=UNKNOWN\n"
            f"PartitionName={PARTITION} Nodes={self.node} Default=YES MaxTime=INFINITE State=UP\n")

    def _accounts(self) -> None:
        manager = ["sacctmgr", "--immediate"]
        self._wait(lambda: self.run(*manager, "add", "cluster", CLUSTER, check=False).returncode == 0, "slurmdbd")
        self.run(*manager, "add", "account", ACCOUNT, f"cluster={CLUSTER}")
        self.run(*manager, "add", "user", "root", f"account={ACCOUNT}", f"cluster={CLUSTER}")

    def start(self) -> "LocalSlurm":
        """Bring the whole cluster up; the node is idle when this returns."""
        for sub in ("etc", "log", "state", "spool"):
            (self.root / sub).mkdir(parents=True, exist_ok=True)
        try:
            self._database()
            self._munge()
            self._write_config()
            self._daemon([_program("slurmdbd"), "-D"], "slurmdbd")
            self._accounts()
            self._daemon([_program("slurmctld"), "-D", "-i", "-f", str(self.conf)], "slurmctld")
            self._daemon([_program("slurmd"), "-D", "--conf-server", f"127.0.0.1:{self.ports['ctld']}", "-N", self.node],
                         "slurmd")
            self._wait(lambda: "idle" in self.run("sinfo", "-h", "-o", "%T", check=False).stdout, "the node (sinfo: idle)")
        except BaseException:
            self.stop()
            raise
        return self

    def stop(self) -> None:
        """End every daemon (TERM, then KILL) in reverse start order."""
        for proc in reversed(self.processes):
            if proc.poll() is None:
                proc.send_signal(signal.SIGTERM)
                try:
                    proc.wait(timeout=20)
                except subprocess.TimeoutExpired:
                    proc.kill()
                    proc.wait()
        self.processes.clear()
        if self.own_munge:
            MUNGE_SOCKET.unlink(missing_ok=True)
        if CONFIGLESS.is_symlink() and str(os.readlink(CONFIGLESS)).startswith(str(self.root)):
            CONFIGLESS.unlink()

    # --- helpers ------------------------------------------------------------------------------

    def _daemon(self, cmd: list[str], name: str) -> None:
        with open(self.root / "log" / f"{name}.stdout", "w") as out:  # (the child keeps its own copy)
            self.processes.append(subprocess.Popen(cmd, stdout=out, stderr=subprocess.STDOUT, env=self.env,
                                                   start_new_session=True, preexec_fn=_die_with_parent))

    def _wait(self, ready, what: str, timeout: float = 60.0) -> None:
        start = time.monotonic()
        while not ready():
            dead = [p.args[0] for p in self.processes if p.poll() is not None]
            if dead:
                raise RuntimeError(f"{dead} ended while waiting for {what}; logs in {self.root / 'log'}")
            if time.monotonic() - start > timeout:
                raise RuntimeError(f"waited {timeout:g} s for {what}; logs in {self.root / 'log'}")
            time.sleep(0.3)

    def run(self, *cmd: str, check: bool = True) -> subprocess.CompletedProcess:
        """Run a SLURM command against this cluster."""
        done = subprocess.run(list(cmd), capture_output=True, text=True, env=self.env, timeout=120)
        if check and done.returncode != 0:
            raise RuntimeError(f"{' '.join(cmd)} failed: {done.stdout}{done.stderr}")
        return done
