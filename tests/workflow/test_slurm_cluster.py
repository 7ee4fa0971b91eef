"""The default workflow on a real single-node SLURM cluster, through Snakemake's SLURM executor.

Runs when the tests run as root on Debian (``make test`` in CI): it installs
``slurmctld slurmd slurm-client munge`` from Debian where missing, starts
munged (as the ``munge`` user), ``slurmctld`` and ``slurmd`` with a minimal
single-node ``slurm.conf`` in a temporary state folder (no accounting, no
cgroups; copied to ``/etc/slurm/slurm.conf`` for the job steps, the previous
file restored afterwards), runs a part of the ``ci`` dataset with
``--workflow-profile profiles/slurm`` (one plant sequence, two paints, their mix:
every rule of the workflow, 54 jobs, against 126 for the whole dataset) and
compares every artifact's checksum with the local run's goldens. A failing
rule must fail the run with the rule's log named. The daemons are stopped by
their pid files.
"""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml

from tests.conftest import ROOT
from tests.goldens import artifact_checksums, read_goldens

PACKAGES = ("slurmctld", "slurmd", "slurm-client", "munge")
RUN_TIMEOUT = 1500  # seconds for the ci part's run through SLURM
# The part of the ci dataset run through SLURM: the sequence that is aligned (scans metres
# apart), two paints and their mix. Every rule runs; each artifact is the whole run's.
SEQUENCE, PAINTS, MIX = "sapling", ("brown", "blue"), "brown_blue"

pytestmark = [
    pytest.mark.workflow,
    pytest.mark.skipif(
        not (hasattr(os, "geteuid") and os.geteuid() == 0 and Path("/etc/debian_version").exists()),
        reason="a real SLURM cluster needs root on Debian (apt-get, daemons); this run is neither",
    ),
]


def _run(command, **keywords):
    return subprocess.run(command, capture_output=True, text=True, check=False, **keywords)


def _install_packages() -> None:
    missing = [
        package
        for package in PACKAGES
        if "install ok installed" not in _run(["dpkg-query", "-W", "-f=${Status}", package]).stdout
    ]
    if not missing:
        return
    environment = {**os.environ, "DEBIAN_FRONTEND": "noninteractive"}
    _run(["apt-get", "update", "-qq"], env=environment)
    result = _run(
        ["apt-get", "install", "-y", "-qq", "--no-install-recommends", *missing], env=environment
    )
    if result.returncode != 0:
        pytest.skip(f"apt-get could not install {missing}: {result.stderr[-500:]}")


def _wait_for(check, seconds: float, what: str) -> None:
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        if check():
            return
        time.sleep(0.5)
    raise RuntimeError(f"{what} did not come up within {seconds} s")


def _stop(pid_file: Path) -> None:
    try:
        pid = int(pid_file.read_text().strip())
    except (OSError, ValueError):
        return
    try:
        os.kill(pid, signal.SIGTERM)
    except ProcessLookupError:
        return
    for _ in range(40):
        try:
            os.kill(pid, 0)
        except ProcessLookupError:
            return
        time.sleep(0.25)
    os.kill(pid, signal.SIGKILL)


@pytest.fixture(scope="module")
def slurm(tmp_path_factory):
    """A running single-node cluster; yields the environment its clients need."""
    _install_packages()
    state = tmp_path_factory.mktemp("slurm")
    key = Path("/etc/munge/munge.key")
    if not key.exists():
        key.parent.mkdir(parents=True, exist_ok=True)
        key.write_bytes(os.urandom(1024))
    shutil.chown(key, "munge", "munge")
    key.chmod(0o400)
    run_munge = Path("/run/munge")
    run_munge.mkdir(parents=True, exist_ok=True)
    shutil.chown(run_munge, "munge", "munge")
    munge_pid = run_munge / "munged.pid"
    if not (run_munge / "munge.socket.2").exists():
        result = _run(["runuser", "-u", "munge", "--", "munged", "--force"])
        assert result.returncode == 0, f"munged did not start: {result.stderr}"
    node = _run(["slurmd", "-C"]).stdout.splitlines()[0]  # this machine as slurmd sees it
    config = state / "slurm.conf"
    config.write_text(
        "\n".join(
            [
                "ClusterName=otmorph",
                "SlurmctldHost=localhost",
                "SlurmUser=root",
                "SlurmdUser=root",
                "AuthType=auth/munge",
                "ProctrackType=proctrack/linuxproc",
                "TaskPlugin=task/none",
                "AccountingStorageType=accounting_storage/none",
                "JobAcctGatherType=jobacct_gather/none",
                "JobCompType=jobcomp/none",
                "SchedulerType=sched/backfill",
                "SelectType=select/cons_tres",
                "SelectTypeParameters=CR_CPU",
                "MinJobAge=300",
                "ReturnToService=2",
                f"StateSaveLocation={state}/ctld",
                f"SlurmdSpoolDir={state}/d",
                f"SlurmctldPidFile={state}/slurmctld.pid",
                f"SlurmdPidFile={state}/slurmd.pid",
                f"SlurmctldLogFile={state}/slurmctld.log",
                f"SlurmdLogFile={state}/slurmd.log",
                # the rules ask for up to 8 GB; let the node take them whatever this machine has
                "SlurmdParameters=config_overrides",
                _node_line(node),
                "PartitionName=debug Nodes=localhost Default=YES MaxTime=INFINITE State=UP",
                "",
            ]
        )
    )
    for folder in ("ctld", "d"):
        (state / folder).mkdir()
    # The plugin's job step starts its nested srun without SLURM_CONF, so the clients inside
    # a job read the default location: put the file there too, and put back what was there.
    system_config = Path("/etc/slurm/slurm.conf")
    previous = system_config.read_bytes() if system_config.exists() else None
    system_config.parent.mkdir(parents=True, exist_ok=True)
    shutil.copyfile(config, system_config)
    environment = {**os.environ, "SLURM_CONF": str(config)}
    for command in (
        ["slurmctld", "-i", "-f", str(config)],
        ["slurmd", "-N", "localhost", "-f", str(config)],
    ):
        result = _run(command, env=environment)
        assert result.returncode == 0, f"{command[0]} did not start: {result.stderr}"

    def node_idle():
        result = _run(["sinfo", "-h", "-o", "%t"], env=environment)
        return result.returncode == 0 and result.stdout.strip() in ("idle", "mix", "alloc")

    try:
        _wait_for(node_idle, 60, "the slurm node")
        yield environment
    finally:
        _stop(state / "slurmd.pid")
        _stop(state / "slurmctld.pid")
        _stop(munge_pid)
        if previous is None:
            system_config.unlink(missing_ok=True)
        else:
            system_config.write_bytes(previous)
        for log in ("slurmctld.log", "slurmd.log"):
            path = state / log
            if path.exists():
                print(f"--- {log} (tail) ---\n" + "\n".join(path.read_text().splitlines()[-15:]))


def _node_line(probe: str) -> str:
    """The node, named localhost, with room for 8 jobs and 8 GB rules on any machine.

    ``SlurmdParameters=config_overrides`` lets slurmd take these figures over the
    hardware's (``slurmd -C``: ``probe``): the ci jobs are small, and most of their
    time is Python starting up, so 8 at once on 2 cores finish sooner.
    """
    fields = dict(part.split("=", 1) for part in probe.split() if "=" in part)
    memory = max(int(fields.get("RealMemory", "1000")), 16000)
    return f"NodeName=localhost CPUs=8 RealMemory={memory} State=UNKNOWN"


def _snakemake(directory: Path, environment: dict, *arguments: str):
    command = [
        "timeout",
        "-k",
        "20",
        str(RUN_TIMEOUT),
        sys.executable,
        "-m",
        "snakemake",
        "--snakefile",
        str(ROOT / "Snakefile"),
        "--workflow-profile",
        str(ROOT / "workflow/profiles/slurm"),
        "--jobs",
        "8",
        "--seconds-between-status-checks",
        "2",
        "--slurm-no-account",
        "--slurm-init-seconds-before-status-checks",
        "5",
        "--default-resources",
        "slurm_partition=debug",
        "mem_mb=1000",
        "runtime=30",
        *arguments,
    ]
    return subprocess.run(
        command,
        cwd=directory,
        env=environment,
        capture_output=True,
        text=True,
        check=False,
    )


def _ci_part() -> dict:
    """The default config cut down to SEQUENCE, PAINTS and MIX (synthetic inputs included)."""
    config = yaml.safe_load((ROOT / "config.yaml").read_text())
    synthetic = config["synthetic"]
    synthetic["plants"] = {SEQUENCE: synthetic["plants"][SEQUENCE]}
    synthetic["paints"] = {paint: synthetic["paints"][paint] for paint in PAINTS}
    config["plants"] = {SEQUENCE: config["plants"][SEQUENCE]}
    config["paints"] = {paint: config["paints"][paint] for paint in PAINTS}
    config["mixes"] = {MIX: config["mixes"][MIX]}
    return config


def _in_part(relative: str) -> bool:
    folders = [f"plants/{SEQUENCE}/", f"mixes/{MIX}/"] + [f"paints/{paint}/" for paint in PAINTS]
    return any(f"/{folder}" in relative for folder in folders)


def test_the_ci_run_through_slurm_gives_the_local_bytes(slurm, tmp_path, capsys):
    (tmp_path / "ci_part.yaml").write_text(yaml.safe_dump(_ci_part(), sort_keys=False))
    started = time.monotonic()
    result = _snakemake(tmp_path, slurm, "--configfile", "ci_part.yaml")
    output = result.stdout + result.stderr
    assert result.returncode == 0, output[-5000:]
    job_ids = [line.strip() for line in output.splitlines() if "SLURM" in line and "jobid" in line]
    with capsys.disabled():
        print(
            f"\nSLURM run of the ci part: {len(job_ids)} jobs in "
            f"{time.monotonic() - started:.0f} s; first and last: {job_ids[:1]} {job_ids[-1:]}"
        )
    assert len(job_ids) == 54  # every job but the local target rule `all`
    goldens = {name: digest for name, digest in read_goldens().items() if _in_part(name)}
    checksums = artifact_checksums(tmp_path)
    assert len(goldens) == 143
    assert sorted(checksums) == sorted(goldens)
    assert [name for name in goldens if goldens[name] != checksums[name]] == []


def test_a_failing_rule_fails_the_run_and_names_its_log(slurm, tmp_path):
    config = yaml.safe_load((ROOT / "config.yaml").read_text())
    (tmp_path / "broken.xyz").write_text("0 0 nan\n")
    config["plants"] = {
        "broken": {"scans": [{"path": "broken.xyz", "time": 0}, {"path": "broken.xyz", "time": 1}]}
    }
    config["paints"], config["mixes"] = {}, {}
    config["synthetic"] = {"directory": "resources/synthetic", "plants": {}, "paints": {}}
    (tmp_path / "c.yaml").write_text(yaml.safe_dump(config))
    result = _snakemake(tmp_path, slurm, "--configfile", "c.yaml")
    output = result.stdout + result.stderr
    assert result.returncode != 0
    assert "results/logs/plants/broken/ingest/scan_000.log" in output, output[-3000:]
    assert "non-finite coordinates" in output
