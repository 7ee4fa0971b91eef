"""One declaration per parameter: the schema, the CLI, the library and the docs agree."""

from __future__ import annotations

import argparse
import dataclasses
import inspect

import pytest
import yaml

from otmorph import config as otmorph_config
from otmorph.cli import build_parser, main
from otmorph.io.scans import COLUMN_NAMES, LABEL_MODES, load_scan
from otmorph.paints.mixing import MIX_MODES
from otmorph.paints.statistics import paint_statistics
from otmorph.parameters import (
    REQUIRED,
    format_table,
    markdown_reference,
    parameter,
    parameters,
)
from otmorph.plants.axes import UP_AXES
from otmorph.plants.correspondence import CANDIDATES, correspond
from otmorph.plants.match import match_segments
from otmorph.plants.segment import hierarchy_from_labels, segment_thin_structures
from otmorph.plants.segment_transport import PREALIGNMENTS, SOLVERS, TransportSettings
from otmorph.plants.skeleton_choice import SKELETON_SETTINGS
from otmorph.plants.virtual import virtual_segments
from otmorph.stages.ingest import ingest_sequence
from otmorph.stages.plants import align_sequence
from otmorph.transport import (
    EXACT_SOLVERS,
    GUIDES,
    priced_sinkhorn,
    sparse_network_simplex,
    sparse_sinkhorn,
)
from tests.conftest import ROOT

# (schema key, library function, its keyword): the library's default must be the schema's.
LIBRARY_DEFAULTS = [
    ("plants.labels", load_scan, "labels"),
    ("plants.mesh_samples", load_scan, "mesh_samples"),
    ("plants.columns", load_scan, "columns"),
    ("seed", load_scan, "seed"),
    ("plants.max_size_ratio", ingest_sequence, "max_size_ratio"),
    ("plants.up_axis", segment_thin_structures, "up_axis"),
    ("plants.segment.k", segment_thin_structures, "k"),
    ("plants.segment.bifurcation_length", segment_thin_structures, "bifurcation_length"),
    ("plants.segment.bifurcation_unit", segment_thin_structures, "bifurcation_unit"),
    ("plants.segment.voxel_fraction", segment_thin_structures, "voxel_fraction"),
    ("plants.segment.min_segment_fraction", segment_thin_structures, "min_segment_fraction"),
    ("plants.segment.level_width", segment_thin_structures, "level_width"),
    ("plants.segment.bifurcation_rule", segment_thin_structures, "bifurcation_rule"),
    ("plants.segment.contact_distance", hierarchy_from_labels, "distance"),
    ("plants.segment.root", hierarchy_from_labels, "root"),
    ("plants.match.wasserstein_points", match_segments, "wasserstein_points"),
    ("plants.match.rescue_factor", match_segments, "rescue_factor"),
    ("plants.transport.k", sparse_sinkhorn, "k"),
    ("plants.transport.k", sparse_network_simplex, "k"),
    ("plants.transport.epsilon_factor", sparse_sinkhorn, "epsilon_factor"),
    ("plants.transport.tolerance", sparse_sinkhorn, "tol"),
    ("plants.transport.max_iterations", sparse_sinkhorn, "max_iter"),
    ("plants.transport.guide", sparse_sinkhorn, "guide"),
    ("plants.transport.guide", sparse_network_simplex, "guide"),
    ("plants.transport.coarse_clusters", sparse_sinkhorn, "coarse_clusters"),
    ("plants.transport.coarse_clusters", sparse_network_simplex, "coarse_clusters"),
    ("plants.transport.max_gap", sparse_network_simplex, "max_gap"),
    ("plants.transport.k", priced_sinkhorn, "k"),
    ("plants.transport.pricing_epsilon_factor", priced_sinkhorn, "epsilon_factor"),
    ("plants.transport.tolerance", priced_sinkhorn, "tol"),
    ("plants.transport.max_iterations", priced_sinkhorn, "max_iter"),
    ("plants.transport.guide", priced_sinkhorn, "guide"),
    ("plants.transport.coarse_clusters", priced_sinkhorn, "coarse_clusters"),
    ("plants.match.candidates", correspond, "candidates"),
    ("plants.match.growth_points", correspond, "growth_points"),
    ("plants.match.wasserstein_points", correspond, "wasserstein_points"),
    ("plants.match.decay", virtual_segments, "decay"),
    ("plants.align.on_failure", align_sequence, "on_failure"),
    ("paints.statistics.max_clusters", paint_statistics, "max_clusters"),
    ("paints.statistics.inverse_cdf_steps", paint_statistics, "inverse_steps"),
    ("paints.statistics.random_size", paint_statistics, "random_size"),
]

# (schema key, the library's tuple of allowed values)
LIBRARY_CHOICES = [
    ("plants.labels", LABEL_MODES),
    ("plants.up_axis", UP_AXES),
    ("plants.segment.skeleton", SKELETON_SETTINGS),
    ("plants.transport.solver", SOLVERS),
    ("plants.transport.prealign", PREALIGNMENTS),
    ("plants.transport.guide", GUIDES),
    ("mixes.solver", EXACT_SOLVERS),
    ("mixes.mode", MIX_MODES),
    ("plants.units", tuple(otmorph_config.METERS_PER_UNIT)),
]


@pytest.mark.parametrize("name", [field.name for field in dataclasses.fields(TransportSettings)])
def test_the_transport_settings_defaults_are_the_schemas(name):
    declared = parameter(f"plants.transport.{name}").default
    assert getattr(TransportSettings(), name) == declared


@pytest.mark.parametrize(("key", "function", "keyword"), LIBRARY_DEFAULTS)
def test_library_defaults_are_the_schemas(key, function, keyword):
    declared = parameter(key).default
    found = inspect.signature(function).parameters[keyword].default
    found = list(found) if isinstance(found, tuple) else found  # a tuple default is a list
    assert found == declared, (
        f"{function.__name__}({keyword}={found!r}), schema {key}: {declared!r}"
    )
    assert type(found) is type(declared) or {type(found), type(declared)} <= {int, float}


@pytest.mark.parametrize(("key", "choices"), LIBRARY_CHOICES)
def test_library_choices_are_the_schemas(key, choices):
    assert tuple(parameter(key).choices) == tuple(choices)


def test_the_schema_lists_the_libraries_candidates_and_columns():
    items = parameter("plants.match.candidates").schema["items"]["enum"]
    assert tuple(items) == tuple(CANDIDATES)
    assert tuple(parameter("plants.columns").schema["items"]["enum"]) == COLUMN_NAMES


def _schema_options():
    """(subcommand, action) for every CLI option declared from the schema."""
    parser = build_parser()
    (subcommands,) = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
    for name, command in subcommands.choices.items():
        for action in command._actions:
            if getattr(action, "schema_key", None):
                yield name, action


def test_cli_options_take_the_schemas_default_type_and_meaning():
    options = list(_schema_options())
    assert len(options) >= 45
    for command, action in options:
        declared = parameter(action.schema_key)
        default = None if declared.default is REQUIRED else declared.default
        assert action.default == default, (command, action.dest)
        assert declared.description.split(";")[0][:30] in action.help.replace("%%", "%")
        if declared.choices and "array" not in declared.types:
            assert list(action.choices) == [c for c in declared.choices if c is not None]


def test_every_stage_parameter_of_the_cli_is_declared_once_in_the_schema():
    # an option spelt like a schema parameter but written by hand would drift from it
    names = {p.name.replace("_", "-") for p in parameters()}
    for command, action in ((n, a) for n, a in _hand_written_options()):
        flag = action.option_strings[0].lstrip("-")
        assert flag not in names or flag in HAND_WRITTEN_NAMESAKES, (command, flag)


# Options that share a schema parameter's name but mean something else in their command.
HAND_WRITTEN_NAMESAKES = {"weights"}  # paint-realise: one weight vector, not the list


def _hand_written_options():
    parser = build_parser()
    (subcommands,) = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
    for name, command in subcommands.choices.items():
        for action in command._actions:
            if action.option_strings and not getattr(action, "schema_key", None):
                yield name, action


def test_every_parameter_has_a_meaning_and_a_known_type():
    for declared in parameters():
        assert declared.description, declared.key
        assert set(declared.types) <= {
            "integer", "number", "string", "boolean", "array", "null", "object"
        }, declared.key  # fmt: skip


def test_the_parameter_reference_is_made_from_the_schema():
    committed = (ROOT / "docs" / "parameters.md").read_text(encoding="utf-8")
    assert committed == markdown_reference(), "run tools/write_parameter_reference.py"
    for declared in parameters():
        assert f"`{declared.key}`" in committed, declared.key


def test_params_lists_a_section_and_suggests_for_a_typo(capsys):
    assert main(["params", "segment"]) == 0
    shown = capsys.readouterr().out
    assert "plants.<sequence>.segment.bifurcation_length = 0.15" in shown
    assert "plants.<sequence>.transport.k" not in shown
    assert main(["params", "segmnt"]) == 2
    assert "did you mean segment?" in capsys.readouterr().err
    assert format_table(parameters("plants.transport.k")).startswith(
        "plants.<sequence>.transport.k = 15    [integer, ≥ 1]"
    )


def _leaves(node, prefix=""):
    for name, value in node.items():
        key = f"{prefix}.{name}" if prefix else str(name)
        if isinstance(value, dict) and value:
            yield from _leaves(value, key)
        else:
            yield key, value


def test_the_config_example_shows_every_parameter_at_its_default():
    text = (ROOT / "docs" / "config.md").read_text(encoding="utf-8")
    example = yaml.safe_load(text.split("```yaml\n", 1)[1].split("```", 1)[0])
    shown = dict(_leaves(example))
    for declared in parameters():
        if declared.key.endswith("[]." + declared.name) or declared.default is REQUIRED:
            continue  # the scans, paths and paint names are examples
        if declared.key == "plants.<sequence>.align":  # the shorthand, shown as icp
            assert shown[declared.key] == declared.default
            continue
        if declared.key.startswith("plants.<sequence>.align."):
            continue  # shown in the comment beside the shorthand
        assert declared.key in shown, declared.key
        assert shown[declared.key] == declared.default, declared.key


def test_the_cli_transport_options_are_every_transport_setting():
    from otmorph.cli import TRANSPORT_SETTINGS

    fields = {field.name for field in dataclasses.fields(TransportSettings)}
    assert set(TRANSPORT_SETTINGS) == fields
