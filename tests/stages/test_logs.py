"""Stage logs: what, how far, how long, to the rule's log; an error said once."""

import re

import pytest

from otmorph.stages.logs import Progress, run_logged, stage_logger


def _stage(count, fail=False):
    progress = Progress("items", count)
    step = progress.every(2)
    for done in range(1, count + 1):
        step(done)
    if fail:
        raise ValueError("scan.xyz: scan file is empty (0 bytes)")
    stage_logger().info("wrote %d items", count)
    return count


def test_progress_and_timing_reach_the_log(tmp_path, capsys):
    assert run_logged(tmp_path / "logs/a.log", _stage, count=5) == 5
    log = (tmp_path / "logs/a.log").read_text()
    assert "items: starting, 5 items" in log
    assert [int(n) for n in re.findall(r"items: (\d)/5 done", log)] == [2, 4, 5]
    assert re.search(r"_stage finished in \d+\.\d\d s", log)
    assert "wrote 5 items" in capsys.readouterr().err  # the rule's stderr too


@pytest.mark.parametrize("to_stderr", [True, False])
def test_an_error_is_logged_and_raised_and_said_once(tmp_path, capsys, to_stderr):
    with pytest.raises(ValueError, match="scan file is empty"):
        run_logged(tmp_path / "b.log", _stage, errors_to_stderr=to_stderr, count=1, fail=True)
    assert "ERROR _stage failed: scan.xyz: scan file is empty" in (tmp_path / "b.log").read_text()
    stderr = capsys.readouterr().err
    assert stderr.count("scan file is empty") == (1 if to_stderr else 0)
    assert not stage_logger().handlers  # nothing left behind for the next stage


def test_without_a_log_file_an_error_left_to_the_caller_prints_nothing(capsys):
    with pytest.raises(ValueError):
        run_logged(None, _stage, errors_to_stderr=False, count=1, fail=True)
    assert "scan file is empty" not in capsys.readouterr().err
