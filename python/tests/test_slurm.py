"""The sweep's Slurm array (`scripts/sweep-slurm.sh`) under a real one-node Slurm: this test
starts munged, slurmctld and slurmd on this machine with a configuration of its own, submits
the array with `sbatch --array`, the merge as a job that depends on it, and compares the
merged table with the unsharded sweep's, byte for byte.

It lives with the package's tests because pytest skips with a reason: a machine without
Slurm (`cargo xtask setup` installs Debian's `slurm-wlm` and `munge`) or without root (which
slurmd needs) reports the skip, never a silent pass.
"""

import os
import shutil
import socket
import subprocess
import time
from pathlib import Path

import pytest

DAEMONS = ("munged", "slurmctld", "slurmd", "sbatch", "sinfo", "scontrol")
MUNGE_KEY = Path("/etc/munge/munge.key")


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def configuration(folder: Path, node: str) -> str:
    """A one-node cluster on loopback, its state, spool, logs and munge socket in `folder`,
    every daemon as root, no accounting, CPUs as a consumable resource."""
    return "\n".join(
        [
            "ClusterName=cyberoctopus-test",
            f"SlurmctldHost={node}(127.0.0.1)",
            f"SlurmctldPort={free_port()}",
            f"SlurmdPort={free_port()}",
            "SlurmUser=root",
            "SlurmdUser=root",
            "AuthType=auth/munge",
            "CredType=cred/munge",
            f"AuthInfo=socket={folder}/munge.sock",
            f"StateSaveLocation={folder}/state",
            f"SlurmdSpoolDir={folder}/spool",
            f"SlurmctldPidFile={folder}/slurmctld.pid",
            f"SlurmdPidFile={folder}/slurmd.pid",
            f"SlurmctldLogFile={folder}/slurmctld.log",
            f"SlurmdLogFile={folder}/slurmd.log",
            "ProctrackType=proctrack/linuxproc",
            "TaskPlugin=task/none",
            "SelectType=select/cons_tres",
            "SelectTypeParameters=CR_CPU",
            "SchedulerType=sched/backfill",
            "MpiDefault=none",
            "JobAcctGatherType=jobacct_gather/none",
            "AccountingStorageType=accounting_storage/none",
            "ReturnToService=2",
            f"NodeName={node} NodeAddr=127.0.0.1 CPUs={os.cpu_count() or 1} State=UNKNOWN",
            "PartitionName=test Nodes=ALL Default=YES MaxTime=INFINITE State=UP",
            "",
        ]
    )


@pytest.fixture
def slurm(tmp_path_factory):
    """A running one-node Slurm; yields the environment its commands need."""
    missing = [d for d in DAEMONS if shutil.which(d) is None]
    if missing:
        pytest.skip(
            f"Slurm is not installed (no {', '.join(missing)}): `cargo xtask setup` installs "
            "Debian's slurm-wlm and munge"
        )
    if os.geteuid() != 0:
        pytest.skip("starting slurmd and munged needs root")
    if not MUNGE_KEY.is_file():
        pytest.skip(f"munge has no key at {MUNGE_KEY} (Debian's munge package makes one)")
    # Short paths: the munge socket's must fit a Unix socket's 108 bytes.
    folder = Path(tmp_path_factory.mktemp("slurm"))
    for sub in ("state", "spool"):
        (folder / sub).mkdir()
    node = socket.gethostname().split(".")[0]
    conf = folder / "slurm.conf"
    conf.write_text(configuration(folder, node))
    env = {**os.environ, "SLURM_CONF": str(conf)}
    subprocess.run(
        [
            "munged", "--force", f"--socket={folder}/munge.sock",
            f"--pid-file={folder}/munged.pid", f"--log-file={folder}/munged.log",
            f"--seed-file={folder}/munge.seed",
        ],
        check=True,
    )
    try:
        subprocess.run(["slurmctld", "-c", "-i"], env=env, check=True)
        subprocess.run(["slurmd"], env=env, check=True)
        wait_idle(env, folder)
        yield env
    finally:
        subprocess.run(["scontrol", "shutdown"], env=env, capture_output=True)
        pid = folder / "munged.pid"
        if pid.is_file():
            subprocess.run(["kill", pid.read_text().strip()], capture_output=True)


def wait_idle(env, folder: Path, timeout: float = 60.0) -> None:
    """Waits until the node reports idle; fails with the daemons' logs if it does not."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        state = subprocess.run(
            ["sinfo", "-h", "-o", "%T"], env=env, capture_output=True, text=True
        ).stdout.strip()
        if state == "idle":
            return
        time.sleep(0.5)
    logs = "\n".join(
        f"--- {name}\n{(folder / name).read_text()[-2000:]}"
        for name in ("slurmctld.log", "slurmd.log")
        if (folder / name).is_file()
    )
    pytest.fail(f"the Slurm node did not come up idle in {timeout} s:\n{logs}")


def test_the_sweep_array_runs_under_real_slurm(slurm, bin_dir, root, tmp_path):
    harness = str(bin_dir / "harness")
    spec = str(root / "scenarios" / "sweep-smoke.toml")
    whole = tmp_path / "whole"
    subprocess.run([harness, "sweep", spec, "--out", str(whole), "--quiet"], check=True)

    out = tmp_path / "array"
    env = {**slurm, "HARNESS": harness}
    logs = tmp_path / "logs"
    logs.mkdir()
    array = subprocess.run(
        [
            "sbatch", "--parsable", "--array=1-2", "--cpus-per-task=1",
            f"--output={logs}/task-%a.out", str(root / "scripts" / "sweep-slurm.sh"),
            spec, str(out),
        ],
        env=env, check=True, capture_output=True, text=True,
    ).stdout.strip()
    merged = tmp_path / "merged"
    # The merge waits for the whole array (afterok), and sbatch --wait for the merge.
    subprocess.run(
        [
            "sbatch", "--parsable", "--wait", f"--dependency=afterok:{array}",
            "--kill-on-invalid-dep=yes", "--cpus-per-task=1", f"--output={logs}/merge.out",
            "--wrap", f'"$HARNESS" sweep-merge {out}/shard-1-of-2 {out}/shard-2-of-2 '
            f"--out {merged}",
        ],
        env=env, check=True, capture_output=True, text=True, timeout=600,
    )
    shards = sorted(p.name for p in out.iterdir())
    assert shards == ["shard-1-of-2", "shard-2-of-2"], shards
    assert (merged / "runs.csv").read_bytes() == (whole / "runs.csv").read_bytes()
    # Each share ran as its own array task.
    assert sorted(p.name for p in logs.iterdir()) == ["merge.out", "task-1.out", "task-2.out"]
