import json

import numpy as np
import pytest

from otmorph.errors import InputFileError
from otmorph.io.artifacts import (
    atomic_path,
    npz_bytes,
    read_json,
    read_npz,
    sha256_file,
    write_json,
    write_npz,
)


def test_npz_is_byte_deterministic_and_loads(tmp_path, rng):
    arrays = {"b": rng.random((5, 3)), "a": np.arange(4, dtype=np.int64)}
    first = npz_bytes(arrays)
    second = npz_bytes({"a": arrays["a"], "b": arrays["b"]})  # other insertion order
    assert first == second
    write_npz(tmp_path / "x.npz", arrays)
    loaded = read_npz(tmp_path / "x.npz")
    assert set(loaded) == {"a", "b"}
    np.testing.assert_array_equal(loaded["b"], arrays["b"])


def test_json_is_canonical_and_refuses_nan(tmp_path):
    write_json(tmp_path / "a.json", {"b": np.float64(1.5), "a": [np.int64(2)]})
    text = (tmp_path / "a.json").read_text()
    assert text.index('"a"') < text.index('"b"')
    assert json.loads(text) == {"a": [2], "b": 1.5}
    with pytest.raises(ValueError):
        write_json(tmp_path / "nan.json", {"x": float("nan")})
    assert not (tmp_path / "nan.json").exists()


def test_atomic_write_keeps_earlier_file_on_failure(tmp_path):
    target = tmp_path / "artifact.json"
    write_json(target, {"version": 1})
    before = sha256_file(target)
    with pytest.raises(RuntimeError), atomic_path(target) as temporary:
        temporary.write_text("partial")
        raise RuntimeError("writer crashed")
    assert sha256_file(target) == before
    assert [p.name for p in tmp_path.iterdir()] == ["artifact.json"]


def test_read_errors_name_the_file(tmp_path):
    with pytest.raises(InputFileError, match=r"missing\.json"):
        read_json(tmp_path / "missing.json")
    (tmp_path / "bad.npz").write_bytes(b"not a zip")
    with pytest.raises(InputFileError, match=r"bad\.npz"):
        read_npz(tmp_path / "bad.npz")


def test_npz_keeps_zero_dimensional_and_non_contiguous_arrays(tmp_path):
    matrix = np.arange(12.0).reshape(3, 4)
    write_npz(tmp_path / "s.npz", {"scalar": np.array(7), "view": matrix[:, ::2]})
    loaded = read_npz(tmp_path / "s.npz")
    assert loaded["scalar"].shape == () and int(loaded["scalar"]) == 7
    np.testing.assert_array_equal(loaded["view"], matrix[:, ::2])


def test_artifacts_get_ordinary_permissions(tmp_path, monkeypatch):
    from otmorph.io import artifacts

    monkeypatch.setattr(artifacts, "_UMASK", 0o022)
    artifacts.write_json(tmp_path / "a.json", {"x": 1})
    assert (tmp_path / "a.json").stat().st_mode & 0o777 == 0o644  # not mkstemp's 0600


def test_a_killed_writers_leftover_goes_with_the_next_write(tmp_path):
    from otmorph.io.artifacts import write_bytes

    leftover = tmp_path / ".a.json.x8k2p1.json"  # what mkstemp leaves when SIGKILL strikes
    leftover.write_bytes(b"half")
    other = tmp_path / ".b.json.x8k2p1.json"
    other.write_bytes(b"someone else's")
    write_bytes(tmp_path / "a.json", b"{}")
    assert not leftover.exists() and other.exists()
    assert (tmp_path / "a.json").read_bytes() == b"{}"
