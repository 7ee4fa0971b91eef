"""Bad input through `snakemake`, as a user meets it.

Each case: a message naming the file or config key and the problem, a
non-zero exit, no partial artifact; with --keep-going the valid sequence
beside the bad one still completes.
"""

import shutil

import numpy as np
import pytest
import yaml

from otmorph.io.images import write_exr
from otmorph.io.paints import write_paint_directory
from otmorph.io.ply import ply_bytes
from otmorph.synthetic.paints import synthetic_paint
from tests.conftest import run_snakemake
from tests.goldens import SNAKEMAKE_MARKERS

pytestmark = pytest.mark.workflow


@pytest.fixture(scope="module")
def paint():
    return synthetic_paint("weak_blue", "ci", seed=4)


def _setup(folder, rng, paint):
    """A valid project: sequence 'good' (xyz), sequence 'bad' (edited by each case), one paint."""
    for name in ("good", "bad"):
        (folder / name).mkdir()
        for day in range(2):
            np.savetxt(folder / name / f"{day}.xyz", rng.normal(size=(100, 3)))
    write_paint_directory(folder / "paint", paint)
    config = {
        "plants": {
            name: {
                "scans": [
                    {"path": f"{name}/0.xyz", "time": 0.0},
                    {"path": f"{name}/1.xyz", "time": 1.0},
                ]
            }
            for name in ("good", "bad")
        },
        "paints": {"paint": {"path": "paint"}},
    }
    return config


def _ply_cloud(rng, count):
    points = rng.normal(size=(count, 3)).astype(np.float32)
    return ply_bytes({"x": points[:, 0], "y": points[:, 1], "z": points[:, 2]})


SCAN_CASES = {
    "empty scan file": (
        lambda folder, rng: (folder / "bad/1.xyz").write_text(""),
        "bad/1.xyz",
        "scan file is empty",
    ),
    "non-finite coordinates": (
        lambda folder, rng: (folder / "bad/1.xyz").write_text("0 0 0\n1 nan 2\n3 4 inf\n"),
        "bad/1.xyz",
        "2 of 3 points have non-finite coordinates",
    ),
    "wrong column count": (
        lambda folder, rng: (folder / "bad/1.xyz").write_text("0 0 0 1 2\n"),
        "bad/1.xyz",
        "expected 3 (x y z), 4 (x y z label), 6 (x y z r g b) "
        "or 7 (x y z r g b label) columns, found 5",
    ),
    "truncated PLY": (
        lambda folder, rng: (folder / "bad/1.ply").write_bytes(_ply_cloud(rng, 50)[:-100]),
        "bad/1.ply",
        "truncated PLY",
    ),
    "corrupt PLY": (
        lambda folder, rng: (folder / "bad/1.ply").write_bytes(
            b"ply\nformat binary_little_endian 1.0\nelement vertex 5\n"
            b"property flaot x\nend_header\n"
        ),
        "bad/1.ply",
        "unsupported property",
    ),
}


@pytest.mark.parametrize("case", sorted(SCAN_CASES))
def test_bad_scan(tmp_path, rng, paint, case):
    make, file, message = SCAN_CASES[case]
    config = _setup(tmp_path, rng, paint)
    make(tmp_path, rng)
    config["plants"]["bad"]["scans"][1]["path"] = file
    (tmp_path / "c.yaml").write_text(yaml.safe_dump(config))
    result = run_snakemake(tmp_path, "--configfile", "c.yaml", "--keep-going")
    assert result.returncode != 0
    output = result.stdout + result.stderr
    assert f"{file}: {message}" in output, output[-3000:]
    log = (tmp_path / "results/logs/plants/bad/ingest/scan_001.log").read_text()
    assert f"{file}: {message}" in log
    ingest = tmp_path / "results/plants/bad/ingest"
    assert not (ingest / "scan_001.npz").exists() and not (ingest / "scan_001.json").exists()
    assert not (ingest / "sequence.json").exists()
    # no temporary leftovers (Snakemake marks a finished directory output itself)
    hidden = [p for p in (tmp_path / "results").rglob(".*") if p.name not in SNAKEMAKE_MARKERS]
    assert not hidden
    assert (tmp_path / "results/plants/good/ingest/sequence.json").is_file()
    assert (tmp_path / "results/paints/paint/ingest/paint.json").is_file()


def _remove_slice(folder, paint):
    (folder / "paint/flakes/0003.exr").unlink()


def _resize_slice(folder, paint):
    write_exr(folder / "paint/flakes/0002.exr", np.zeros((40, 96, 3)))


PAINT_CASES = {
    "missing slice": (_remove_slice, "paint/flakes", "missing 0003.exr"),
    "slices of differing sizes": (
        _resize_slice,
        "paint/flakes/0002.exr",
        "slice is 96×40, but 0000.exr is 96×96",
    ),
}


@pytest.mark.parametrize("case", sorted(PAINT_CASES))
def test_bad_paint(tmp_path, rng, paint, case):
    make, file, message = PAINT_CASES[case]
    config = _setup(tmp_path, rng, paint)
    make(tmp_path, paint)
    (tmp_path / "c.yaml").write_text(yaml.safe_dump(config))
    result = run_snakemake(tmp_path, "--configfile", "c.yaml", "--keep-going")
    assert result.returncode != 0
    output = result.stdout + result.stderr
    assert file in output and message in output, output[-3000:]
    assert not (tmp_path / "results/paints/paint/ingest/flakes.npz").exists()
    assert not (tmp_path / "results/paints/paint/ingest/paint.json").exists()
    assert (tmp_path / "results/plants/good/ingest/sequence.json").is_file()


def _config_case(edit):
    def make(config):
        edit(config)
        return config

    return make


CONFIG_CASES = {
    "unknown key": (
        _config_case(lambda c: c["plants"]["bad"].update(colour="green")),
        "'colour' was unexpected",
    ),
    "wrong type": (
        _config_case(lambda c: c["plants"]["bad"]["scans"][0].update(time="monday")),
        "'monday' is not of type 'number'",
    ),
    "times not increasing": (
        _config_case(lambda c: c["plants"]["bad"]["scans"][1].update(time=0.0)),
        "config key 'plants.bad.scans[1].time': scan times must increase strictly",
    ),
    "missing file": (
        _config_case(lambda c: c["plants"]["bad"]["scans"][1].update(path="bad/absent.ply")),
        "config key 'plants.bad.scans[1].path': 'bad/absent.ply'",
    ),
    "mix weights": (
        _config_case(
            lambda c: c.update(
                mixes={"m": {"paints": ["paint", "paint2"], "weights": [[0.5, 0.5]]}}
            )
        ),
        "config key 'mixes.m.paints[1]': unknown paint 'paint2'",
    ),
}


@pytest.mark.parametrize("case", sorted(CONFIG_CASES))
def test_bad_config_is_refused_before_anything_runs(tmp_path, rng, paint, case):
    make, message = CONFIG_CASES[case]
    config = make(_setup(tmp_path, rng, paint))
    (tmp_path / "c.yaml").write_text(yaml.safe_dump(config))
    result = run_snakemake(tmp_path, "--configfile", "c.yaml")
    assert result.returncode != 0
    assert message in result.stdout + result.stderr, (result.stdout + result.stderr)[-3000:]
    assert not (tmp_path / "results").exists()


def test_rerun_after_fixing_the_input(tmp_path, rng, paint):
    config = _setup(tmp_path, rng, paint)
    good_copy = tmp_path / "bad/1.backup"
    shutil.copy(tmp_path / "bad/1.xyz", good_copy)
    (tmp_path / "bad/1.xyz").write_text("")
    (tmp_path / "c.yaml").write_text(yaml.safe_dump(config))
    assert run_snakemake(tmp_path, "--configfile", "c.yaml").returncode != 0
    shutil.copy(good_copy, tmp_path / "bad/1.xyz")
    result = run_snakemake(tmp_path, "--configfile", "c.yaml")
    assert result.returncode == 0, result.stderr
    assert (tmp_path / "results/plants/bad/ingest/sequence.json").is_file()
