"""The same bytes whatever the core count and the working directory.

The default-run fixture (``tests/workflow/conftest.py``) runs with ``--cores 2`` in one
temporary folder and is compared with the goldens; this runs ``--cores 1`` in
another folder (a different absolute path, so any path leaking into an
artifact shows) and must give every golden checksum again.
"""

import pytest

from tests.goldens import artifact_checksums, read_goldens, run_default_workflow

pytestmark = pytest.mark.workflow


def test_one_core_in_another_folder_gives_the_golden_bytes(tmp_path):
    directory = tmp_path / "elsewhere" / "deeper"
    directory.mkdir(parents=True)
    run_default_workflow(directory, cores=1)
    goldens = read_goldens()
    checksums = artifact_checksums(directory)
    assert sorted(checksums) == sorted(goldens)
    assert [name for name in goldens if goldens[name] != checksums[name]] == []
