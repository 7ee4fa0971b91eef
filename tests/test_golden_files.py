"""Which golden file a machine's run is held to (one per floating-point behaviour)."""

import re

from tests.goldens import (
    GOLDEN_DIRECTORY,
    UNFINGERPRINTED_GOLDEN_FILE,
    golden_file,
    machine_fingerprint,
)


def test_the_fingerprint_is_stable_and_picks_its_own_file_or_the_unfingerprinted_one():
    fingerprint = machine_fingerprint()
    assert re.fullmatch(r"[0-9a-f]{12}", fingerprint) and fingerprint == machine_fingerprint()
    assert golden_file("000000000000") == UNFINGERPRINTED_GOLDEN_FILE
    own = GOLDEN_DIRECTORY / f"ci.{fingerprint}.sha256"
    assert golden_file() == (own if own.exists() else UNFINGERPRINTED_GOLDEN_FILE)
    # every golden file lists the same artifacts: the machines differ in bits, not in outputs
    listed = []
    for path in sorted(GOLDEN_DIRECTORY.glob("ci*.sha256")):
        lines = path.read_text(encoding="utf-8").splitlines()
        listed.append(sorted(line.split()[1] for line in lines if not line.startswith("#")))
    assert listed and all(names == listed[0] for names in listed)
