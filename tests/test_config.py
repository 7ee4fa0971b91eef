"""Config schema (defaults, unknown keys, types) and the checks beyond it."""

import copy

import pytest
import yaml

from otmorph.config import check_config, load_config, missing_inputs, validate_config
from otmorph.errors import ConfigError, InputFileError
from tests.conftest import ROOT

MINIMAL = {
    "plants": {"p": {"scans": [{"path": "a.xyz", "time": 0}, {"path": "b.xyz", "time": 1}]}},
    "paints": {"red": {"path": "paints/red"}, "blue": {"path": "paints/blue"}},
    "mixes": {"m": {"paints": ["red", "blue"], "weights": [[0.5, 0.5]]}},
}


def test_defaults_are_filled():
    config = validate_config(MINIMAL)
    assert config["seed"] == 0
    assert config["plants"]["p"]["labels"] == "none"
    assert config["plants"]["p"]["up_axis"] == "z"
    assert config["synthetic"] == {"directory": "resources/synthetic", "plants": {}, "paints": {}}
    assert "seed" not in MINIMAL  # the input is not modified


def test_default_config_is_valid():
    config = load_config(ROOT / "config.yaml")
    assert set(config["plants"]) == set(config["synthetic"]["plants"])
    assert missing_inputs(config) == []


@pytest.mark.parametrize(
    ("change", "key", "message"),
    [
        (lambda c: c.update(colour="red"), "colour", "unknown key; known keys: "),
        (
            lambda c: c["plants"]["p"].update(lables="none"),
            "plants.p.lables",
            "unknown key; did you mean 'labels'",
        ),
        (
            lambda c: c["plants"]["p"]["scans"][0].update(time="noon"),
            "plants.p.scans[0].time",
            "not of type 'number'",
        ),
        (lambda c: c["plants"]["p"].update(labels="auto"), "plants.p.labels", "is not one of"),
        (
            lambda c: c["plants"]["p"].update(mesh_samples=-5),
            "plants.p.mesh_samples",
            "less than the minimum",
        ),
        (lambda c: c["plants"]["p"]["scans"].pop(), "plants.p.scans", "too short"),
        (lambda c: c.update(seed=1.5), "seed", "not of type 'integer'"),
        (lambda c: c["paints"].update({"bad name": {"path": "x"}}), "paints", "does not match"),
    ],
)
def test_schema_errors_name_the_key(change, key, message):
    config = copy.deepcopy(MINIMAL)
    change(config)
    with pytest.raises(ConfigError, match=message) as error:
        validate_config(config)
    assert error.value.key == key


@pytest.mark.parametrize(
    ("change", "key", "message"),
    [
        (
            lambda c: c["plants"]["p"]["scans"][1].update(time=0),
            "plants.p.scans[1].time",
            "increase strictly",
        ),
        (lambda c: c["mixes"]["m"].update(weights=[[0.7, 0.7]]), "mixes.m.weights[0]", "sum to 1"),
        (
            lambda c: c["mixes"]["m"].update(weights=[[1.0]]),
            "mixes.m.weights[0]",
            "expected 2 weights",
        ),
        (
            lambda c: c["mixes"]["m"].update(paints=["red", "green"]),
            "mixes.m.paints[1]",
            "unknown paint 'green'",
        ),
        (
            lambda c: c["synthetic"]["plants"].update(q={}),
            "synthetic.plants.q",
            "no plants.q entry",
        ),
        (
            lambda c: c["synthetic"]["plants"].update(p={}),
            "plants.p.scans[0].path",
            "resources/synthetic/plants/p/scan_000.ply",
        ),
    ],
)
def test_semantic_errors_name_the_key(change, key, message):
    config = validate_config(MINIMAL)
    change(config)
    config = validate_config(config)
    with pytest.raises(ConfigError, match=message) as error:
        check_config(config)
    assert error.value.key == key


def test_extrapolating_weights_are_allowed():
    config = validate_config(MINIMAL)
    config["mixes"]["m"]["weights"] = [[1.25, -0.25], [-0.5, 1.5]]
    check_config(config)


def test_missing_inputs_are_listed(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "a.xyz").write_text("0 0 0\n")
    config = validate_config(MINIMAL)
    assert missing_inputs(config) == [
        ("plants.p.scans[1].path", "b.xyz"),
        ("paints.red.path", "paints/red"),
        ("paints.blue.path", "paints/blue"),
    ]


def test_load_config_errors(tmp_path):
    with pytest.raises(InputFileError, match=r"none\.yaml: config file does not exist"):
        load_config(tmp_path / "none.yaml")
    (tmp_path / "bad.yaml").write_text("plants: [\n")
    with pytest.raises(InputFileError, match=r"bad\.yaml: not valid YAML"):
        load_config(tmp_path / "bad.yaml")
    (tmp_path / "ok.yaml").write_text(yaml.safe_dump(MINIMAL))
    assert load_config(tmp_path / "ok.yaml")["mixes"]["m"]["weights"] == [[0.5, 0.5]]


def test_columns_and_units_are_checked_and_units_set_meters_per_unit():
    from otmorph.config import config_errors, export_settings

    config = copy.deepcopy(MINIMAL)
    entry = config["plants"]["p"]
    entry.update(columns=["x", "y", "z", "intensity"], labels="column")
    _, errors = config_errors(config)
    assert [str(error) for error in errors] == [
        "config key 'plants.p.labels': 'column' needs a label column, but columns "
        "['x', 'y', 'z', 'intensity'] names none"
    ]
    entry.update(columns=["x", "x", "z"], labels="none", units="mm")
    _, errors = config_errors(config)
    assert [error.key for error in errors] == ["plants.p.columns"]
    entry["columns"] = None
    validated = validate_config(config)["plants"]["p"]
    assert export_settings(validated)["meters_per_unit"] == 0.001
    validated["export"]["meters_per_unit"] = 0.5  # given: it wins over units
    assert export_settings(validated)["meters_per_unit"] == 0.5
    assert export_settings(validate_config(MINIMAL)["plants"]["p"])["meters_per_unit"] == 1.0
