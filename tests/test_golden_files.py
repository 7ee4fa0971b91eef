"""Which golden file a machine's run is held to, and what a mismatch reports."""

import re

from tests.goldens import (
    DEFAULT_GOLDEN_FILE,
    GOLDEN_DIRECTORY,
    golden_file,
    machine_fingerprint,
    mismatch_report,
    recorded_fingerprint,
)


def test_the_fingerprint_is_stable_and_picks_its_own_file_or_the_default_one():
    fingerprint = machine_fingerprint()
    assert re.fullmatch(r"[0-9a-f]{12}", fingerprint) and fingerprint == machine_fingerprint()
    assert golden_file("000000000000") == DEFAULT_GOLDEN_FILE
    own = GOLDEN_DIRECTORY / f"ci.{fingerprint}.sha256"
    assert golden_file() == (own if own.exists() else DEFAULT_GOLDEN_FILE)
    assert re.fullmatch(r"[0-9a-f]{12}", recorded_fingerprint() or "")
    # every golden file lists the same artifacts: the machines differ in bits, not in outputs
    listed = []
    for path in sorted(GOLDEN_DIRECTORY.glob("ci*.sha256")):
        lines = path.read_text(encoding="utf-8").splitlines()
        listed.append(sorted(line.split()[1] for line in lines if not line.startswith("#")))
    assert listed and all(names == listed[0] for names in listed)


def test_a_mismatch_names_the_machine_and_gives_its_checksums_to_record():
    goldens = {"results/a.npz": "0" * 64, "results/b.json": "1" * 64}
    assert mismatch_report(goldens, dict(goldens)) == ""
    report = mismatch_report(goldens, {"results/a.npz": "2" * 64, "results/c.png": "3" * 64})
    lines = report.splitlines()
    assert lines[0].startswith("3 artifacts differ from tests/goldens/ci")
    assert machine_fingerprint() in lines[0]
    assert lines[1:] == [
        f"{'2' * 64}  results/a.npz",
        f"{'-' * 64}  results/b.json",
        f"{'3' * 64}  results/c.png",
    ]
