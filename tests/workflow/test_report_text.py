"""The report's opening text says what the run did: plants, paints, mixes or any of them."""

from typing import ClassVar

import jinja2
import pytest

from tests.conftest import ROOT

TEMPLATE = (ROOT / "workflow/report/workflow.rst").read_text(encoding="utf-8")


def _text(plants=(), paints=(), mixes=()):
    sections = {"plants": plants, "paints": paints, "mixes": mixes}

    class Snakemake:
        config: ClassVar = {name: {key: {} for key in keys} for name, keys in sections.items()}

    # Snakemake renders the workflow description with jinja2 and this one variable
    return (
        jinja2.Environment(undefined=jinja2.StrictUndefined)
        .from_string(TEMPLATE)
        .render(snakemake=Snakemake)
    )


def test_a_plant_only_run_says_nothing_of_paints():
    text = _text(plants=["tomato"])
    assert "1 plant sequence (tomato)" in text
    assert "paint" not in text.lower()


@pytest.mark.parametrize(
    ("paints", "mixes", "expected"),
    [
        (["brown"], [], "This run turned 1 measured paint (brown) into"),
        (["brown", "blue"], ["pair"], "mixed them in 1 mix (pair; chapter 3)"),
    ],
)
def test_a_paint_only_run_says_nothing_of_plants(paints, mixes, expected):
    text = _text(paints=paints, mixes=mixes)
    assert expected in text
    assert "plant" not in text.lower()


def test_a_run_of_both_names_both():
    text = _text(plants=["a", "b"], paints=["p"])
    assert "2 plant sequences (a, b)" in text and "It turned 1 measured paint (p)" in text
