"""The workflow configuration: schema validation with defaults, and checks beyond the schema.

The Snakefile validates with Snakemake's ``validate`` against
``workflow/schemas/config.schema.yaml`` and then calls :func:`check_config`;
the CLI calls :func:`load_config`, which does both. Every error names the
config key, what was expected and what was found.
"""

from __future__ import annotations

import copy
import functools
import math
from pathlib import Path
from typing import Any

import jsonschema
import yaml

from otmorph.errors import ConfigError

SCHEMA_PATH = Path(__file__).resolve().parents[2] / "workflow" / "schemas" / "config.schema.yaml"
WEIGHT_SUM_TOLERANCE = 1e-9


def synthetic_scan_path(directory: str, sequence: str, index: int) -> str:
    """Where the synthetic generator writes scan ``index`` of ``sequence``."""
    return f"{directory}/plants/{sequence}/scan_{index:03d}.ply"


def synthetic_paint_path(directory: str, paint: str) -> str:
    """Where the synthetic generator writes the paint directory of ``paint``."""
    return f"{directory}/paints/{paint}"


def align_settings(value: str | dict[str, Any]) -> dict[str, str]:
    """A sequence's validated ``align`` entry as ``{"method", "on_failure"}``.

    The config may give the method alone (``align: icp``) or the object; the
    defaults are the schema's.
    """
    settings = dict(_align_defaults())
    settings.update({"method": value} if isinstance(value, str) else value)
    return settings


@functools.cache
def _align_defaults() -> tuple[tuple[str, str], ...]:
    """The schema's defaults of the ``align`` object, read once (rules ask per job)."""
    schema = load_schema()["properties"]["plants"]["additionalProperties"]["properties"]
    (branch,) = [entry for entry in schema["align"]["oneOf"] if entry["type"] == "object"]
    return tuple((name, entry["default"]) for name, entry in branch["properties"].items())


def load_schema() -> dict[str, Any]:
    if not SCHEMA_PATH.is_file():
        raise FileNotFoundError(
            f"{SCHEMA_PATH}: config schema not found; otmorph must be installed from its "
            "source checkout (pip install -e .)"
        )
    return yaml.safe_load(SCHEMA_PATH.read_text(encoding="utf-8"))


def load_config(path: str | Path) -> dict[str, Any]:
    """Read a config file, fill defaults, validate, and check it (see :func:`check_config`)."""
    path = Path(path)
    if not path.is_file():
        raise ConfigError("--configfile", f"file '{path}' does not exist")
    try:
        config = yaml.safe_load(path.read_text(encoding="utf-8")) or {}
    except yaml.YAMLError as error:
        raise ConfigError("--configfile", f"'{path}' is not valid YAML ({error})") from None
    config = validate_config(config)
    check_config(config)
    return config


def validate_config(config: dict[str, Any]) -> dict[str, Any]:
    """Validate ``config`` against the schema and return a copy with defaults filled in."""
    config = copy.deepcopy(config)
    schema = load_schema()
    validator = _validator_with_defaults(jsonschema.Draft202012Validator)(schema)
    errors = sorted(validator.iter_errors(config), key=lambda error: list(error.absolute_path))
    if errors:
        error = _most_relevant(errors[0])
        key = ".".join(str(part) for part in error.absolute_path) or "(top level)"
        raise ConfigError(key, error.message)
    return config


def _most_relevant(error: jsonschema.ValidationError) -> jsonschema.ValidationError:
    """For a value that may take several forms (``oneOf``), the error of the form it has.

    ``align: {on_failure: maybe}`` is reported as "'maybe' is not one of ['error',
    'warn']" at ``...align.on_failure``, not as "not valid under any of the given
    schemas".
    """
    checker = jsonschema.Draft202012Validator.TYPE_CHECKER
    while error.validator in ("oneOf", "anyOf") and error.context:
        branches = error.validator_value

        def same_form(suberror, branches=branches, instance=error.instance) -> bool:
            kind = branches[suberror.relative_schema_path[0]].get("type")
            return kind is None or checker.is_type(instance, kind)

        candidates = [suberror for suberror in error.context if same_form(suberror)]
        error = jsonschema.exceptions.best_match(candidates or error.context)
    return error


def check_config(config: dict[str, Any]) -> None:
    """Checks beyond the schema: time order, paint references, weight sums, synthetic names.

    Parameters
    ----------
    config : dict
        A configuration already validated against the schema (defaults filled).

    Raises
    ------
    ConfigError
    """
    synthetic = config.get("synthetic", {})
    for sequence, entry in config.get("plants", {}).items():
        times = [scan["time"] for scan in entry["scans"]]
        for index in range(1, len(times)):
            if not times[index] > times[index - 1]:
                raise ConfigError(
                    f"plants.{sequence}.scans[{index}].time",
                    f"scan times must increase strictly; found {times[index]} after "
                    f"{times[index - 1]} (times: {times})",
                )
        if not all(math.isfinite(time) for time in times):
            raise ConfigError(f"plants.{sequence}.scans", f"times must be finite, found {times}")
    for sequence in synthetic.get("plants", {}):
        if sequence not in config.get("plants", {}):
            raise ConfigError(
                f"synthetic.plants.{sequence}",
                f"no plants.{sequence} entry lists the scan times to generate",
            )
        for index, scan in enumerate(config["plants"][sequence]["scans"]):
            expected = synthetic_scan_path(synthetic["directory"], sequence, index)
            if scan["path"] != expected:
                raise ConfigError(
                    f"plants.{sequence}.scans[{index}].path",
                    f"a synthetic sequence's scans live at '{expected}', found '{scan['path']}'",
                )
        if config["plants"][sequence]["labels"] == "column" and (
            synthetic["plants"][sequence]["labels"] == "none"
        ):
            raise ConfigError(
                f"plants.{sequence}.labels",
                f"'column' needs labels, but synthetic.plants.{sequence}.labels is 'none'",
            )
    for paint in synthetic.get("paints", {}):
        expected = synthetic_paint_path(synthetic["directory"], paint)
        found = config.get("paints", {}).get(paint, {}).get("path")
        if found != expected:
            raise ConfigError(
                f"paints.{paint}.path",
                f"the synthetic paint '{paint}' lives at '{expected}', found {found!r}",
            )
    paints = config.get("paints", {})
    for mix, entry in config.get("mixes", {}).items():
        for index, paint in enumerate(entry["paints"]):
            if paint not in paints:
                raise ConfigError(
                    f"mixes.{mix}.paints[{index}]",
                    f"unknown paint '{paint}'; known paints: {sorted(paints)}",
                )
        if len(set(entry["paints"])) != len(entry["paints"]):
            raise ConfigError(f"mixes.{mix}.paints", f"paints repeat: {entry['paints']}")
        for index, weights in enumerate(entry["weights"]):
            if len(weights) != len(entry["paints"]):
                raise ConfigError(
                    f"mixes.{mix}.weights[{index}]",
                    f"expected {len(entry['paints'])} weights (one per paint), "
                    f"found {len(weights)}",
                )
            if abs(sum(weights) - 1.0) > WEIGHT_SUM_TOLERANCE:
                raise ConfigError(
                    f"mixes.{mix}.weights[{index}]",
                    f"weights must sum to 1, found {weights} summing to {sum(weights)!r}",
                )


def missing_inputs(config: dict[str, Any]) -> list[tuple[str, str]]:
    """(config key, path) of every scan and paint input that neither exists nor is generated."""
    synthetic = config.get("synthetic", {})
    missing = []
    for sequence, entry in config.get("plants", {}).items():
        if sequence in synthetic.get("plants", {}):
            continue
        for index, scan in enumerate(entry["scans"]):
            if not Path(scan["path"]).exists():
                missing.append((f"plants.{sequence}.scans[{index}].path", scan["path"]))
    for paint, entry in config.get("paints", {}).items():
        if paint not in synthetic.get("paints", {}) and not Path(entry["path"]).is_dir():
            missing.append((f"paints.{paint}.path", entry["path"]))
    return missing


def _validator_with_defaults(base):
    """A jsonschema validator class that also fills in ``default`` values."""
    validate_properties = base.VALIDATORS["properties"]

    def fill_defaults(validator, properties, instance, schema):
        if isinstance(instance, dict):
            for name, subschema in properties.items():
                if "default" in subschema and name not in instance:
                    instance[name] = copy.deepcopy(subschema["default"])
        yield from validate_properties(validator, properties, instance, schema)

    return jsonschema.validators.extend(base, {"properties": fill_defaults})
