"""Every configurable parameter, read from the one declaration: the config schema.

The schema (``otmorph/schemas/config.schema.yaml``) gives each parameter its
type, default, range and meaning. This module walks it so that the other
places a parameter appears are made from it rather than written again:

* :func:`add_option` gives a CLI subcommand an option with the schema's type,
  choices, default and description;
* :func:`parameters` and :func:`format_table` list them (``otmorph params``);
* the tests compare the library's keyword defaults with :func:`parameter`.

Keys are dotted paths with a placeholder where the config names an entry:
``plants.<sequence>.segment.k``, ``paints.<paint>.statistics.max_clusters``.
"""

from __future__ import annotations

import argparse
import difflib
import functools
from dataclasses import dataclass
from typing import Any

from otmorph.config import load_schema

# The placeholder of a name the user chooses, per top-level section.
ENTRY_NAMES = {"plants": "<sequence>", "paints": "<paint>", "mixes": "<mix>"}
_JSON_TYPES = {"integer": int, "number": float, "string": str, "boolean": bool}


@dataclass(frozen=True)
class Parameter:
    """One leaf of the config schema.

    Attributes
    ----------
    key : str
        Dotted path, e.g. ``plants.<sequence>.segment.k``.
    types : tuple of str
        JSON types allowed (``integer``, ``number``, ``string``, ``boolean``,
        ``array``, ``null``, ``object``).
    default : Any
        The schema's default; ``REQUIRED`` when the key must be given.
    choices : tuple or None
        The allowed values, where the schema enumerates them.
    bounds : str
        The range as text (``≥ 1``, ``> 0``, ``[0, 1)``), empty when unbounded.
    description : str
    schema : dict
        The parameter's own schema entry.
    """

    key: str
    types: tuple[str, ...]
    default: Any
    choices: tuple | None
    bounds: str
    description: str
    schema: dict

    @property
    def name(self) -> str:
        """The last part of the key (``k``)."""
        return self.key.rsplit(".", 1)[-1]

    @property
    def short_key(self) -> str:
        """The key without placeholders (``plants.segment.k``), as :func:`parameter` takes it."""
        return ".".join(part for part in self.key.split(".") if not part.startswith("<"))


REQUIRED = object()


def parameters(section: str | None = None) -> list[Parameter]:
    """Every parameter of the schema, in its order, or those under ``section``.

    Parameters
    ----------
    section : str, optional
        A key or any dotted run of its parts, placeholders left out:
        ``segment``, ``plants.transport``, ``paints``, ``export.meters_per_unit``.

    Raises
    ------
    ValueError
        ``section`` matches no parameter (the message suggests close names).
    """
    found = list(_declared())
    if section is None:
        return found
    wanted = section.strip(".").split(".")

    def under(parameter: Parameter) -> bool:
        parts = parameter.short_key.split(".")
        return any(parts[i : i + len(wanted)] == wanted for i in range(len(parts)))

    selected = [parameter for parameter in found if under(parameter)]
    if not selected:
        names = sorted({part for p in found for part in p.short_key.split(".")})
        close = difflib.get_close_matches(wanted[-1], names, n=3)
        hint = f"; did you mean {' or '.join(close)}?" if close else ""
        raise ValueError(f"section: no parameter under '{section}'{hint}")
    return selected


def parameter(short_key: str) -> Parameter:
    """The parameter at ``short_key`` (placeholders left out: ``plants.segment.k``)."""
    for candidate in parameters():
        if candidate.short_key == short_key:
            return candidate
    raise ValueError(f"short_key: no parameter '{short_key}' in the config schema")


def add_option(command: argparse.ArgumentParser, short_key: str, flag: str | None = None):
    """Give ``command`` the option of parameter ``short_key``, as the schema declares it.

    Type, choices, default and help come from the schema; ``flag`` defaults to
    ``--`` and the parameter's name with ``-`` for ``_``. A boolean becomes a
    switch; an array takes several values.
    """
    declared = parameter(short_key)
    flag = flag or "--" + declared.name.replace("_", "-")
    default = None if declared.default is REQUIRED else declared.default
    help_text = declared.description.replace("%", "%%")
    shown = "required" if declared.default is REQUIRED else f"default: {_shown(default)}"
    help_text += f" ({shown}{'; ' + declared.bounds if declared.bounds else ''})"
    options: dict[str, Any] = {"default": default, "help": help_text}
    if declared.default is REQUIRED:
        options["required"] = True
    if "boolean" in declared.types:
        options["action"] = "store_true"
    elif "array" in declared.types:
        items = declared.schema.get("items", {})
        options["nargs"] = "+"
        if "enum" in items:
            options["choices"] = items["enum"]
    elif declared.choices is not None:
        options["choices"] = [choice for choice in declared.choices if choice is not None]
    else:
        converters = [_JSON_TYPES[kind] for kind in declared.types if kind in _JSON_TYPES]
        if converters:
            options["type"] = _converter(converters)
    action = command.add_argument(flag, **options)
    action.schema_key = short_key  # the tests find the declared options by it
    return action


def format_table(selected: list[Parameter]) -> str:
    """A plain-text listing: key, default and range, then the meaning, indented."""
    lines = []
    for entry in selected:
        default = "(required)" if entry.default is REQUIRED else _shown(entry.default)
        kinds = "|".join(entry.types)
        allowed = f", one of {list(entry.choices)}" if entry.choices else ""
        bounds = f", {entry.bounds}" if entry.bounds else ""
        lines.append(f"{entry.key} = {default}    [{kinds}{allowed}{bounds}]")
        if entry.description:
            lines.append(f"    {entry.description}")
    return "\n".join(lines)


def markdown_reference() -> str:
    """``docs/parameters.md``: every parameter in a table per section, made from the schema.

    ``tools/write_parameter_reference.py`` writes it; a test fails when the
    committed file differs, so the docs cannot drift from the schema.
    """
    lines = [
        "# Parameter reference",
        "",
        "Made from the config schema (`src/otmorph/schemas/config.schema.yaml`) by",
        "`tools/write_parameter_reference.py`; do not edit by hand. `otmorph params [section]`",
        "prints the same. `<sequence>`, `<paint>` and `<mix>` stand for names you choose.",
    ]
    section = None
    for entry in parameters():
        parts = entry.short_key.split(".")
        heading = ".".join(parts[:-1]) or "top level"
        if heading != section:
            section = heading
            lines += ["", f"## {heading}", "", "| key | default | allowed | meaning |"]
            lines.append("|---|---|---|---|")
        default = "required" if entry.default is REQUIRED else f"`{_shown(entry.default)}`"
        allowed = "|".join(entry.types)
        if entry.choices:
            allowed = ", ".join(f"`{_shown(choice)}`" for choice in entry.choices)
        elif "array" in entry.types and "enum" in entry.schema.get("items", {}):
            allowed = "list of " + ", ".join(f"`{c}`" for c in entry.schema["items"]["enum"])
        if entry.bounds:
            allowed += f", {entry.bounds}"
        meaning = entry.description.replace("|", "\\|")
        lines.append(f"| `{entry.key}` | {default} | {allowed} | {meaning} |")
    return "\n".join(lines) + "\n"


@functools.cache
def _declared() -> tuple[Parameter, ...]:
    """Every parameter, walked once per process (the CLI's parser looks up 71)."""
    return tuple(_walk(load_schema(), ""))


def _walk(schema: dict, prefix: str):
    properties = schema.get("properties")
    if properties is None and isinstance(schema.get("additionalProperties"), dict):
        name = ENTRY_NAMES.get(prefix.split(".")[-1], "<name>")
        yield from _walk(schema["additionalProperties"], f"{prefix}.{name}")
        return
    required = set(schema.get("required", ()))
    for name, entry in (properties or {}).items():
        key = f"{prefix}.{name}" if prefix else name
        object_form = _object_form(entry)
        if object_form is not None and (
            "properties" in object_form or isinstance(object_form.get("additionalProperties"), dict)
        ):
            if "oneOf" in entry:  # a shorthand beside the object (align: icp): list both
                yield _leaf(key, entry, name in required)
            yield from _walk(object_form, key)
            continue
        if entry.get("type") == "array" and entry.get("items", {}).get("type") == "object":
            yield from _walk(entry["items"], f"{key}[]")
            continue
        yield _leaf(key, entry, name in required)


def _object_form(entry: dict) -> dict | None:
    if entry.get("type") == "object":
        return entry
    for branch in entry.get("oneOf", ()):
        if branch.get("type") == "object":
            return branch
    return None


def _leaf(key: str, entry: dict, required: bool) -> Parameter:
    kinds = entry.get("type")
    if kinds is None:
        kinds = sorted({branch.get("type") for branch in entry.get("oneOf", ())} - {None})
        kinds = kinds or ["string"]
    kinds = (kinds,) if isinstance(kinds, str) else tuple(kinds)
    choices = entry.get("enum")
    if choices is None and "oneOf" in entry:
        choices = [value for branch in entry["oneOf"] for value in branch.get("enum", ())] or None
    default = entry.get("default", REQUIRED if required else None)
    return Parameter(
        key=key,
        types=kinds,
        default=default,
        choices=tuple(choices) if choices is not None else None,
        bounds=_bounds(entry),
        description=" ".join(str(entry.get("description", "")).split()),
        schema=entry,
    )


def _bounds(entry: dict) -> str:
    low = ("≥", entry["minimum"]) if "minimum" in entry else None
    low = (">", entry["exclusiveMinimum"]) if "exclusiveMinimum" in entry else low
    high = ("≤", entry["maximum"]) if "maximum" in entry else None
    high = ("<", entry["exclusiveMaximum"]) if "exclusiveMaximum" in entry else high
    return ", ".join(f"{bound[0]} {bound[1]}" for bound in (low, high) if bound is not None)


def _converter(converters):
    """argparse's ``type``: the first JSON type the text parses as (integer before number)."""

    def convert(text: str):
        for kind in converters:
            try:
                return kind(text)
            except ValueError:
                continue
        names = " or ".join(kind.__name__ for kind in converters)
        raise argparse.ArgumentTypeError(f"expected {names}, received {text!r}")

    return convert


def _shown(value: Any) -> str:
    if value is None:
        return "null"
    if isinstance(value, bool):
        return str(value).lower()
    return str(value)
