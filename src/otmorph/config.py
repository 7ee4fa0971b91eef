"""The workflow configuration: schema validation with defaults, and checks beyond the schema.

The schema ships inside the package (``otmorph/schemas/config.schema.yaml``,
:data:`SCHEMA_PATH`). The Snakefile validates with Snakemake's ``validate``
against it and first calls :func:`validate_config` and :func:`check_config`;
the CLI calls :func:`load_config`, which does both. Every error names the
config key, what was expected and what was found.
"""

from __future__ import annotations

import copy
import difflib
import functools
import math
from pathlib import Path
from typing import Any

import jsonschema
import yaml

from otmorph.errors import ConfigError, ConfigErrors, InputFileError

SCHEMA_PATH = Path(__file__).resolve().parent / "schemas" / "config.schema.yaml"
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


# Metres per unit of each ``units`` value.
METERS_PER_UNIT = {"m": 1.0, "cm": 0.01, "mm": 0.001, "in": 0.0254}


def export_settings(entry: dict[str, Any]) -> dict[str, Any]:
    """A validated sequence's ``export`` entry with ``meters_per_unit`` resolved from ``units``."""
    settings = dict(entry["export"])
    if settings.get("meters_per_unit") is None:
        settings["meters_per_unit"] = METERS_PER_UNIT[entry.get("units", "m")]
    return settings


@functools.cache
def _align_defaults() -> tuple[tuple[str, str], ...]:
    """The schema's defaults of the ``align`` object, read once (rules ask per job)."""
    schema = load_schema()["properties"]["plants"]["additionalProperties"]["properties"]
    (branch,) = [entry for entry in schema["align"]["oneOf"] if entry["type"] == "object"]
    return tuple((name, entry["default"]) for name, entry in branch["properties"].items())


def load_schema() -> dict[str, Any]:
    """The config schema, a copy the caller may change."""
    return copy.deepcopy(_parsed_schema())


@functools.cache
def _parsed_schema() -> dict[str, Any]:
    """The schema file, parsed once per process (28 ms a parse; the CLI asks 71 times)."""
    if not SCHEMA_PATH.is_file():
        raise FileNotFoundError(
            f"{SCHEMA_PATH}: config schema not found; the otmorph installation is incomplete "
            "(reinstall it: pip install .)"
        )
    return yaml.safe_load(SCHEMA_PATH.read_text(encoding="utf-8"))


def load_config(path: str | Path) -> dict[str, Any]:
    """Read a config file, fill defaults, validate, and check it.

    Raises
    ------
    InputFileError
        The file is missing or not YAML.
    ConfigError
        Every problem at once (a :class:`~otmorph.errors.ConfigErrors` when several).
    """
    config = read_config_file(path)
    config, errors = config_errors(config)
    if errors:
        raise errors[0] if len(errors) == 1 else ConfigErrors(errors)
    return config


def read_config_file(path: str | Path) -> dict[str, Any]:
    """The YAML mapping in ``path`` (an empty file is an empty config)."""
    path = Path(path)
    if not path.is_file():
        raise InputFileError(path, "config file does not exist")
    try:
        config = yaml.safe_load(path.read_text(encoding="utf-8")) or {}
    except yaml.YAMLError as error:
        raise InputFileError(path, f"not valid YAML ({error})") from None
    if not isinstance(config, dict):
        raise InputFileError(path, f"expected a mapping of keys, found {type(config).__name__}")
    return config


def config_errors(config: dict[str, Any]) -> tuple[dict[str, Any], list[ConfigError]]:
    """A copy of ``config`` with defaults filled, and every problem it has.

    The schema's errors come first, each once, with one spelling of key paths
    (``plants.p.scans[1].time``) and a suggestion for a misspelt key. The
    checks beyond the schema (:func:`config_problems`) follow; where the schema
    already failed they run only as far as the config's shape allows.
    """
    config, errors = config_errors_of_schema(config)
    try:
        errors.extend(config_problems(config))
    except (KeyError, TypeError, AttributeError):
        if not errors:
            raise
    unique = {str(error): error for error in errors}  # one line per problem
    return config, list(unique.values())


def validate_config(config: dict[str, Any]) -> dict[str, Any]:
    """Validate ``config`` against the schema and return a copy with defaults filled in.

    Raises :class:`~otmorph.errors.ConfigError` (every schema error at once).
    """
    config, errors = config_errors_of_schema(config)
    if errors:
        raise errors[0] if len(errors) == 1 else ConfigErrors(errors)
    return config


def config_errors_of_schema(config: dict[str, Any]) -> tuple[dict[str, Any], list[ConfigError]]:
    """As :func:`config_errors`, the schema's errors alone."""
    config = copy.deepcopy(config)
    validator = _validator_with_defaults(jsonschema.Draft202012Validator)(load_schema())
    errors = []
    for error in sorted(validator.iter_errors(config), key=lambda e: list(map(str, e.path))):
        errors.extend(_schema_errors(_most_relevant(error)))
    return config, list({str(error): error for error in errors}.values())


def key_path(parts) -> str:
    """A config key as the messages spell it: ``plants.p.scans[1].time``."""
    text = ""
    for part in parts:
        text += f"[{part}]" if isinstance(part, int) else (f".{part}" if text else str(part))
    return text or "(top level)"


def _schema_errors(error: jsonschema.ValidationError) -> list[ConfigError]:
    """One ConfigError per problem of ``error``; unknown keys get a "did you mean"."""
    key = key_path(error.absolute_path)
    if error.validator == "additionalProperties" and isinstance(error.instance, dict):
        allowed = list(error.schema.get("properties", {}))
        unknown = [name for name in error.instance if name not in allowed]
        found = []
        for name in unknown:
            close = difflib.get_close_matches(str(name), allowed, n=1, cutoff=0.75)
            hint = f"; did you mean '{close[0]}'?" if close else f"; known keys: {allowed}"
            found.append(ConfigError(key_path([*error.absolute_path, name]), f"unknown key{hint}"))
        if found:
            return found
    return [ConfigError(key, error.message)]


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
    """Raise the problems :func:`config_problems` finds (all of them, when several)."""
    problems = config_problems(config)
    if problems:
        raise problems[0] if len(problems) == 1 else ConfigErrors(problems)


def config_problems(config: dict[str, Any]) -> list[ConfigError]:
    """Checks beyond the schema: time order, columns, units, references, weights, synthetic names.

    Parameters
    ----------
    config : dict
        A configuration already validated against the schema (defaults filled).

    Returns
    -------
    list of ConfigError
        Every problem found, in config order.
    """
    from otmorph.io.scans import column_problem

    problems: list[ConfigError] = []
    synthetic = config.get("synthetic", {})
    for sequence, entry in config.get("plants", {}).items():
        key = f"plants.{sequence}"
        times = [scan["time"] for scan in entry["scans"]]
        for index in range(1, len(times)):
            if not times[index] > times[index - 1]:
                problems.append(
                    ConfigError(
                        f"{key}.scans[{index}].time",
                        f"scan times must increase strictly; found {times[index]} after "
                        f"{times[index - 1]} (times: {times})",
                    )
                )
                break
        if not all(math.isfinite(time) for time in times):
            problems.append(ConfigError(f"{key}.scans", f"times must be finite, found {times}"))
        columns = entry.get("columns")
        if columns is not None:
            problem = column_problem(columns)
            if problem:
                problems.append(ConfigError(f"{key}.columns", problem))
            elif entry["labels"] == "column" and "label" not in columns:
                problems.append(
                    ConfigError(
                        f"{key}.labels",
                        f"'column' needs a label column, but columns {columns} names none",
                    )
                )
    for sequence in synthetic.get("plants", {}):
        if sequence not in config.get("plants", {}):
            problems.append(
                ConfigError(
                    f"synthetic.plants.{sequence}",
                    f"no plants.{sequence} entry lists the scan times to generate",
                )
            )
            continue
        for index, scan in enumerate(config["plants"][sequence]["scans"]):
            expected = synthetic_scan_path(synthetic["directory"], sequence, index)
            if scan["path"] != expected:
                problems.append(
                    ConfigError(
                        f"plants.{sequence}.scans[{index}].path",
                        f"a synthetic sequence's scans live at '{expected}', found "
                        f"'{scan['path']}'",
                    )
                )
        if config["plants"][sequence]["labels"] == "column" and (
            synthetic["plants"][sequence]["labels"] == "none"
        ):
            problems.append(
                ConfigError(
                    f"plants.{sequence}.labels",
                    f"'column' needs labels, but synthetic.plants.{sequence}.labels is 'none'",
                )
            )
    for paint in synthetic.get("paints", {}):
        expected = synthetic_paint_path(synthetic["directory"], paint)
        found = config.get("paints", {}).get(paint, {}).get("path")
        if found != expected:
            problems.append(
                ConfigError(
                    f"paints.{paint}.path",
                    f"the synthetic paint '{paint}' lives at '{expected}', found {found!r}",
                )
            )
    paints = config.get("paints", {})
    for mix, entry in config.get("mixes", {}).items():
        for index, paint in enumerate(entry["paints"]):
            if paint not in paints:
                close = difflib.get_close_matches(paint, list(paints), n=1)
                hint = f"; did you mean '{close[0]}'?" if close else ""
                problems.append(
                    ConfigError(
                        f"mixes.{mix}.paints[{index}]",
                        f"unknown paint '{paint}'; known paints: {sorted(paints)}{hint}",
                    )
                )
        if len(set(entry["paints"])) != len(entry["paints"]):
            problems.append(ConfigError(f"mixes.{mix}.paints", f"paints repeat: {entry['paints']}"))
        for index, weights in enumerate(entry["weights"]):
            if len(weights) != len(entry["paints"]):
                problems.append(
                    ConfigError(
                        f"mixes.{mix}.weights[{index}]",
                        f"expected {len(entry['paints'])} weights (one per paint), "
                        f"found {len(weights)}",
                    )
                )
            elif abs(sum(weights) - 1.0) > WEIGHT_SUM_TOLERANCE:
                problems.append(
                    ConfigError(
                        f"mixes.{mix}.weights[{index}]",
                        f"weights must sum to 1, found {weights} summing to {sum(weights)!r}",
                    )
                )
    return problems


def _solver_in(*solvers):
    """A condition: the sequence's transport solver is one of ``solvers``."""
    return lambda entry: entry["transport"]["solver"] in solvers


# A parameter whose description opens with one of these applies only where the
# condition holds (the schema is the one place that says so).
_APPLIES_WHEN = {
    "Unlabelled scans with skeleton level_sets or auto": lambda entry: (
        entry["labels"] == "none" and entry["segment"]["skeleton"] in ("level_sets", "auto")
    ),
    "Unlabelled scans": lambda entry: entry["labels"] == "none",
    "Labelled scans": lambda entry: entry["labels"] != "none",
    "Sinkhorn": _solver_in("sinkhorn"),
    "Sinkhorn, priced_sinkhorn and auto": _solver_in("sinkhorn", "priced_sinkhorn", "auto"),
    "Network simplex": _solver_in("network_simplex"),
    "Network simplex, priced_sinkhorn and auto": _solver_in(
        "network_simplex", "priced_sinkhorn", "auto"
    ),
    "priced_sinkhorn and auto": _solver_in("priced_sinkhorn", "auto"),
    "auto": _solver_in("auto"),
}


def unused_settings(given: dict[str, Any], config: dict[str, Any]) -> list[str]:
    """Notes on parameters set in ``given`` that this config's other choices leave unused.

    Parameters
    ----------
    given : dict
        The config as the user wrote it (before defaults).
    config : dict
        The same, validated (defaults filled).

    Returns
    -------
    list of str
        One note per parameter, naming its key and why it has no effect:
        ``plants.p.match.rescue_factor is set, but applies to unlabelled scans
        only (this sequence has labels: column)``.
    """
    from otmorph.parameters import parameters

    notes = []
    for name, entry in given.get("plants", {}).items():
        validated = config["plants"][name]
        for declared in parameters("plants"):
            parts = declared.short_key.split(".")[1:]  # below plants.<sequence>
            node = entry
            for part in parts:
                node = node.get(part) if isinstance(node, dict) else None
            if node is None:
                continue
            for clause, applies in _APPLIES_WHEN.items():
                if declared.description.startswith(clause + ";"):
                    if not applies(validated):
                        notes.append(
                            f"plants.{name}.{'.'.join(parts)} is set, but applies to "
                            f"{clause[0].lower() + clause[1:]} only (this sequence has labels: "
                            f"{validated['labels']}, skeleton: {validated['segment']['skeleton']}, "
                            f"solver: {validated['transport']['solver']})"
                        )
                    break
    return notes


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
