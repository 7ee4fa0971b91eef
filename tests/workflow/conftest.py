"""The default run, shared by every workflow test module that reads its results."""

import os
import signal
import subprocess
import sys
import time

import pytest

from tests.conftest import ROOT
from tests.goldens import run_default_workflow


def _paint_statistics_running(directory):
    """A paint_stats job has started writing its log but not its stats.json."""
    for log in (directory / "results/logs/paints").glob("*/stats.log"):
        if (
            "starting" in log.read_text()
            and not (directory / f"results/paints/{log.parent.name}/stats/stats.json").exists()
        ):
            return True
    return False


def _transport_running(directory):
    """Some but not all point-pair artifacts of the transport stage are written."""
    done = list((directory / "results/plants").glob("*/transport/*.npz"))
    return 0 < len(done) < 15


INTERRUPTIONS = {"paint statistics": _paint_statistics_running, "transport": _transport_running}


@pytest.fixture(scope="session")
def default_run(tmp_path_factory):
    """The default run, killed with SIGKILL in the paint statistics and in the transport
    stage and each time run again: the tests below check that it is the golden run."""
    directory = tmp_path_factory.mktemp("default_run")
    command = [sys.executable, "-m", "snakemake", "--snakefile", str(ROOT / "Snakefile"),
               "--cores", "2", "--configfile", str(ROOT / "config.yaml"), "--quiet"]  # fmt: skip
    killed = []
    for name, running in INTERRUPTIONS.items():
        process = subprocess.Popen(
            command, cwd=directory, start_new_session=True,
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
        )  # fmt: skip
        deadline = time.monotonic() + 600
        while process.poll() is None and not running(directory) and time.monotonic() < deadline:
            time.sleep(0.02)
        if process.poll() is None:
            os.killpg(process.pid, signal.SIGKILL)
            killed.append(name)
        process.wait()
        # what a user does after a kill: the lock it left goes first
        subprocess.run([*command, "--unlock"], cwd=directory, capture_output=True, check=True)
    run_default_workflow(directory)
    directory.joinpath(".killed").write_text(",".join(killed))
    return directory
