"""The smoke-scale DAG through snakemake-executor-plugin-slurm on a real single-node Slurm cluster on
this host (slurmctld + slurmd, plus slurmdbd on a private MariaDB: plugin 1.4.0 polls job states
with `sacct` only, which needs accounting storage).

Opt-in and root-only: `pytest -m slurm tests/slurm` (about 12 minutes on an idle 2-core machine,
plus the package install on a fresh one). apt-installs slurm-wlm, munge, slurmdbd and mariadb-server
if missing (without starting their system services), then runs every daemon in the foreground from
a temporary directory, on free ports, with its own munge socket and database (no slurm.conf under
/etc, no system service; only /etc/munge/munge.key is read if present), and stops them all at the
end."""

import os
import pathlib
import re
import shutil
import socket
import subprocess
import sys
import tempfile
import time

import pytest
import yaml

pytestmark = pytest.mark.slurm

ROOT = pathlib.Path(__file__).resolve().parents[2]
PROFILE = ROOT / "profiles/slurm"
PYTHON = ROOT / ".venv/bin/python" if (ROOT / ".venv/bin/python").exists() else pathlib.Path(sys.executable)
PARTITION = "debug"
SBIN_PATH = os.pathsep.join([os.environ.get("PATH", ""), "/usr/sbin", "/sbin"])
DAEMONS = ("munged", "mariadbd", "slurmdbd", "slurmctld", "slurmd")
APT_PACKAGES = ["slurm-wlm", "munge", "slurmdbd", "mariadb-server"]
DB_PASS = "auginsert-slurm-test"


def _which(name: str) -> str | None:
    return shutil.which(name, path=SBIN_PATH)


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _wait(what: str, check, timeout: float = 90.0, procs=()):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        for name, p in procs:
            if p.poll() is not None:
                raise RuntimeError(f"{name} exited with {p.returncode} while waiting for {what}")
        if check():
            return
        time.sleep(1)
    raise TimeoutError(f"timed out after {timeout:.0f} s waiting for {what}")


def _ok(cmd: list[str], env: dict) -> bool:
    return subprocess.run(cmd, env=env, capture_output=True, text=True).returncode == 0


def _out(cmd: list[str], env: dict) -> str:
    return subprocess.run(cmd, env=env, capture_output=True, text=True, check=True).stdout


def _install_packages():
    if all(_which(d) for d in DAEMONS):
        return
    env = {**os.environ, "DEBIAN_FRONTEND": "noninteractive"}
    # Keep the packages' init scripts from starting system services (munge, mariadb, slurm*) that
    # would outlive the test: policy-rc.d exit 101 = "not allowed" (used by invoke-rc.d and
    # deb-systemd-invoke). Only ours, only for the install.
    policy = pathlib.Path("/usr/sbin/policy-rc.d")
    ours = not policy.exists()
    if ours:
        policy.write_text("#!/bin/sh\nexit 101\n")
        policy.chmod(0o755)
    try:
        subprocess.run(["apt-get", "update", "-qq"], env=env, check=True, timeout=600)
        subprocess.run(["apt-get", "install", "-y", "-qq", "--no-install-recommends", *APT_PACKAGES],
                       env=env, check=True, timeout=900)  # fmt: skip
    finally:
        if ours:
            policy.unlink()
    missing = [d for d in DAEMONS if not _which(d)]
    assert not missing, f"still missing after apt-get install: {missing}"


def _real_memory_mb() -> int:
    """A bit under the memory available now, so that slurmd does not report less than configured."""
    info = dict(line.split(":", 1) for line in pathlib.Path("/proc/meminfo").read_text().splitlines())
    return int(int(info["MemAvailable"].split()[0]) / 1024 * 0.8)


@pytest.fixture(scope="module")
def slurm(request):
    """A running single-node cluster; yields the environment for Slurm clients (SLURM_CONF, PATH)."""
    if "slurm" not in (request.config.getoption("markexpr") or ""):
        pytest.skip("opt-in (installs and runs Slurm as root, ~15 min): pytest -m slurm tests/slurm")
    if os.geteuid() != 0:
        pytest.skip("needs root: installs Debian packages and runs slurmctld/slurmd/slurmdbd/munged")
    if not shutil.which("apt-get"):
        pytest.skip("needs apt-get (Debian/Ubuntu) to install Slurm")
    mem = _real_memory_mb()
    max_mem = 6000  # train_policy's mem_mb, the largest request of the smoke DAG
    if mem < max_mem:
        pytest.skip(f"needs about {max_mem / 0.8 / 1024:.1f} GiB of available memory (Slurm would get {mem} MB)")
    _install_packages()

    # munged wants every directory above its socket searchable by all: not pytest's 0700 tmp_path.
    base = pathlib.Path(tempfile.mkdtemp(prefix="auginsert-slurm-"))
    base.chmod(0o755)
    for d in ("state", "spool", "db", "log"):
        (base / d).mkdir()
    host = socket.gethostname().split(".")[0]
    cpus = os.cpu_count() or 1
    ports = {k: _free_port() for k in ("ctld", "slurmd", "dbd", "db")}
    munge_socket = base / "munge.socket"
    log = base / "log"

    # munge: the host's key if there is one, else a new one; root-owned copy for our munged.
    key = base / "munge.key"
    system_key = pathlib.Path("/etc/munge/munge.key")
    key.write_bytes(system_key.read_bytes() if system_key.exists() else os.urandom(1024))
    key.chmod(0o400)

    conf = base / "slurm.conf"
    auth = f"AuthType=auth/munge\nAuthInfo=socket={munge_socket}\n"
    conf.write_text(
        f"""ClusterName=auginsert
SlurmctldHost={host}(127.0.0.1)
SlurmctldPort={ports["ctld"]}
SlurmdPort={ports["slurmd"]}
SlurmUser=root
SlurmdUser=root
{auth}StateSaveLocation={base / "state"}
SlurmdSpoolDir={base / "spool"}
SlurmctldPidFile={base / "slurmctld.pid"}
SlurmdPidFile={base / "slurmd.pid"}
SlurmctldLogFile={log / "slurmctld.log"}
SlurmdLogFile={log / "slurmd.log"}
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core_Memory
SlurmdParameters=config_overrides
MpiDefault=none
JobAcctGatherType=jobacct_gather/none
JobCompType=jobcomp/none
AccountingStorageType=accounting_storage/slurmdbd
AccountingStorageHost=127.0.0.1
AccountingStoragePort={ports["dbd"]}
AccountingStoragePass={munge_socket}
MinJobAge=3600
ReturnToService=2
NodeName={host} NodeAddr=127.0.0.1 CPUs={cpus} RealMemory={mem} State=UNKNOWN
PartitionName={PARTITION} Nodes=ALL Default=YES MaxTime=INFINITE State=UP
"""
    )
    dbd_conf = base / "slurmdbd.conf"  # found next to slurm.conf (SLURM_CONF)
    dbd_conf.write_text(
        f"""{auth}DbdHost={host}
DbdAddr=127.0.0.1
DbdPort={ports["dbd"]}
SlurmUser=root
PidFile={base / "slurmdbd.pid"}
LogFile={log / "slurmdbd.log"}
StorageType=accounting_storage/mysql
StorageHost=127.0.0.1
StoragePort={ports["db"]}
StorageUser=slurm
StoragePass={DB_PASS}
StorageLoc=slurm_acct_db
"""
    )
    dbd_conf.chmod(0o600)  # slurmdbd refuses a readable config (it holds the password)

    env = {**os.environ, "SLURM_CONF": str(conf), "USER": "root", "PATH": f"{PYTHON.parent}{os.pathsep}{SBIN_PATH}"}
    db_socket = base / "mysqld.sock"
    procs: list[tuple[str, subprocess.Popen]] = []  # the daemons, in start order, run in the foreground

    def start(name: str, cmd: list[str]):
        with open(log / f"{name}.out", "w") as out:
            procs.append((name, subprocess.Popen(cmd, env=env, stdout=out, stderr=subprocess.STDOUT)))

    try:
        start("munged", [_which("munged"), "-F", f"--key-file={key}", f"--socket={munge_socket}",
                         f"--pid-file={base / 'munged.pid'}", f"--log-file={log / 'munged.log'}",
                         f"--seed-file={base / 'munged.seed'}"])  # fmt: skip
        _wait("munged", lambda: munge_socket.exists(), procs=procs)

        subprocess.run([_which("mariadb-install-db"), "--no-defaults", f"--datadir={base / 'db'}", "--user=root",
                        "--skip-test-db"], env=env, check=True, capture_output=True)  # fmt: skip
        start("mariadbd", [_which("mariadbd"), "--no-defaults", f"--datadir={base / 'db'}", "--user=root",
                           f"--socket={db_socket}", f"--port={ports['db']}", "--bind-address=127.0.0.1",
                           f"--pid-file={base / 'mysqld.pid'}", "--innodb-buffer-pool-size=64M",
                           "--skip-log-bin"])  # fmt: skip
        db = [_which("mariadb"), "--no-defaults", f"--socket={db_socket}", "-u", "root"]
        _wait("mariadbd", lambda: _ok([*db, "-e", "SELECT 1"], env), procs=procs)
        subprocess.run([*db, "-e", f"CREATE USER 'slurm'@'127.0.0.1' IDENTIFIED BY '{DB_PASS}'; "
                        "GRANT ALL ON slurm_acct_db.* TO 'slurm'@'127.0.0.1';"], env=env, check=True)  # fmt: skip

        start("slurmdbd", [_which("slurmdbd"), "-D"])
        _wait("slurmdbd", lambda: _ok(["sacctmgr", "-n", "list", "cluster"], env), procs=procs)
        start("slurmctld", [_which("slurmctld"), "-D", "-c"])  # registers the cluster with slurmdbd
        start("slurmd", [_which("slurmd"), "-D"])
        sinfo = ["sinfo", "-h", "-N", "-o", "%t"]
        _wait("the node to be idle in sinfo", lambda: _out(sinfo, env).split() == ["idle"], procs=procs)
        _wait("sacct", lambda: _ok(["sacct", "-n", "-X"], env), procs=procs)
        yield env
    finally:
        if any(name == "slurmctld" for name, _ in procs):
            subprocess.run(["scancel", "--full", "--user=root"], env=env, capture_output=True, timeout=60)
            time.sleep(2)
        for _, p in reversed(procs):
            p.terminate()
            try:
                p.wait(timeout=30)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait()
        if request.session.testsfailed:
            for f in sorted(log.glob("*")):
                print(f"--- {f.name} (last 2000 chars)\n{f.read_text(errors='replace')[-2000:]}")
        shutil.rmtree(base, ignore_errors=True)


def _overrides() -> list[str]:
    """This cluster's partition and no GPU (the node has none; a GPU-less cluster must still run
    every training rule: train.device cpu asks none). Command-line --default-resources replaces the
    profile's mapping as a whole, so every entry is repeated; the per-stage resources come from the
    config (auginsert.plan.resources)."""
    profile = yaml.safe_load((PROFILE / "config.yaml").read_text())
    default = {**profile["default-resources"], "slurm_partition": PARTITION}
    return ["--default-resources", *(f"{k}={v}" for k, v in default.items()),
            "--config", "scale=smoke", "train={device: cpu}"]  # fmt: skip


def test_smoke_dag_runs_through_slurm(slurm, tmp_path):
    workdir = tmp_path / "run"
    workdir.mkdir()
    cmd = [
        str(PYTHON), "-m", "snakemake",
        "--snakefile", str(ROOT / "Snakefile"),
        "--configfile", str(ROOT / "config/config.yaml"),
        "--directory", str(workdir),
        "--profile", str(PROFILE),
        *_overrides(),
    ]  # fmt: skip
    since = time.strftime("%Y-%m-%dT%H:%M:%S")  # sacct's default window starts at midnight
    start = time.monotonic()
    out = subprocess.run(cmd, cwd=workdir, env=slurm, capture_output=True, text=True, timeout=1500)
    elapsed = time.monotonic() - start
    log = out.stdout + out.stderr
    (tmp_path / "snakemake.log").write_text(log)
    assert out.returncode == 0, log[-6000:]

    assert (workdir / "results/aggregate/success.csv").is_file()
    figures = sorted(p.name for p in (workdir / "results/figures").glob("*.png"))
    assert figures, "no figures"

    # Every non-local job went through sbatch, and Slurm ran it to completion.
    submitted = re.findall(r"has been submitted with SLURM jobid (\d+)", log)
    assert submitted, log[-3000:]
    squeue = _out(["squeue", "-h", "-t", "all", "-o", "%i|%T|%k"], slurm).split()  # MinJobAge keeps finished jobs
    jobs = {i: (state, comment) for i, state, comment in (line.split("|", 2) for line in squeue)}
    assert set(submitted) <= set(jobs)
    assert {jobs[i][0] for i in submitted} == {"COMPLETED"}
    rules = {re.sub(r"^rule_(.+?)(_wildcards_.*)?$", r"\1", jobs[i][1]) for i in submitted}
    assert {"demos_collect", "augment_replay", "augment_merge", "train_policy", "train_policy_head",
            "evaluate_policy", "evaluate_policy_head", "evaluate_benchmark"} <= rules  # fmt: skip
    assert not {r for r in rules if r.startswith(("aggregate_", "figures_"))}  # localrules stay local
    sacct = _out(["sacct", "-n", "-X", "-P", "-o", "JobIDRaw,State", "-S", since], slurm).split()
    assert {line.split("|")[0] for line in sacct} >= set(submitted)

    # The plugin's per-job logs (kept by slurm-keep-successful-logs in the profile).
    logs = workdir / ".snakemake/slurm_logs"
    for rule in ("train_policy", "train_policy_head", "evaluate_policy", "evaluate_policy_head"):
        assert list((logs / f"rule_{rule}").rglob("*.log")), f"no Slurm job log for {rule}"
    print(f"\nslurm smoke DAG: {len(submitted)} sbatch jobs, {len(figures)} figures, {elapsed:.0f} s")
