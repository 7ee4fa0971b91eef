"""Paint mixing: the transport per row, interpolatable clusters, realisations, three paints."""

import numpy as np
import pytest
from scipy.spatial.distance import cdist

from otmorph.paints.analytic import AnalyticParameters, mix_analytic
from otmorph.paints.color import linear_rgb_to_lab
from otmorph.paints.mixing import (
    FlakeRealiser,
    add_paint,
    checked_weights,
    interpolatable_flakes,
    realise_corners,
    single_paint,
)
from otmorph.paints.reconstruct import reconstruct_slice
from otmorph.paints.statistics import ClusterTable, paint_statistics
from otmorph.synthetic import synthetic_paint
from otmorph.transport import solve_exact

PAINTS = ("sparkling_brown", "weak_blue", "flip_flop")


@pytest.fixture(scope="module")
def measured():
    return [synthetic_paint(name, preset="ci", seed=1) for name in PAINTS]


@pytest.fixture(scope="module")
def statistics(measured):
    return [paint_statistics(paint.flakes, levels=3) for paint in measured]


@pytest.fixture(scope="module")
def tables(statistics):
    return [paint.table() for paint in statistics]


@pytest.fixture(scope="module")
def two(tables):
    return interpolatable_flakes(tables[:2])


@pytest.fixture(scope="module")
def three(tables):
    return interpolatable_flakes(tables)


@pytest.fixture(scope="module")
def five_tables(tables):
    others = [
        paint_statistics(synthetic_paint(name, preset="ci", seed=2).flakes, levels=3).table()
        for name in PAINTS[:2]
    ]
    return tables + others


@pytest.fixture(scope="module")
def five(five_tables):
    return interpolatable_flakes(five_tables)


def _grouped(material, low, high, paint_sources, row):
    """{(box of the paint's cluster): probability} of one realised row, boxes merged."""
    rows = slice(int(material.row_offsets[row]), int(material.row_offsets[row + 1]))
    merged = {}
    for source, probability in zip(paint_sources[rows], material.probabilities[rows], strict=True):
        merged[int(source)] = merged.get(int(source), 0.0) + probability
    boxes = {}
    for index, (lo, hi, source) in enumerate(
        zip(low[rows], high[rows], paint_sources[rows], strict=True)
    ):
        boxes.setdefault(int(source), (lo, hi, index))
    return merged, boxes


def test_table_round_trips_through_arrays(tables):
    again = ClusterTable.from_arrays(tables[0].to_arrays())
    np.testing.assert_array_equal(again.probabilities, tables[0].probabilities)
    np.testing.assert_array_equal(again.low, tables[0].low)
    assert again.sizes == tables[0].sizes and again.num_slices == tables[0].num_slices


def test_table_refuses_inconsistent_arrays(tables):
    arrays = tables[0].to_arrays()
    arrays["low"] = arrays["low"][:-1]
    with pytest.raises(ValueError, match="clusters in every array"):
        ClusterTable.from_arrays(arrays, "brown/clusters.npz")


def test_mass_is_conserved_per_row_and_plans_are_vertices(tables, two):
    material, (diagnostics,) = two
    assert material.num_rows == tables[0].num_rows
    for row in range(material.num_rows):
        rows = slice(int(material.row_offsets[row]), int(material.row_offsets[row + 1]))
        probabilities = material.probabilities[rows]
        assert np.all(probabilities > 0)
        assert abs(probabilities.sum() - 1.0) < 1e-12
        # both marginals: the source clusters' p_i and the target clusters' q_j
        for paint, table in enumerate(tables[:2]):
            sums = np.bincount(material.sources[rows, paint], probabilities)
            np.testing.assert_allclose(sums, table.probabilities[table.rows(row)], atol=1e-12)
        entry = diagnostics[row]
        assert entry["interpolatable_clusters"] == len(probabilities) <= entry["vertex_bound"]
        assert entry["marginal_error"] < 1e-12


def test_each_plan_is_optimal_against_cbc(tables, two):
    """The network simplex's cost equals the LP optimum CBC finds (thesis route)."""
    _, (diagnostics,) = two
    source, target = tables[0], tables[1]
    for row in (0, 7, source.num_rows - 1):
        a, b = source.probabilities[source.rows(row)], target.probabilities[target.rows(row)]
        cost = cdist(
            0.5 * (source.low + source.high)[source.rows(row)],
            0.5 * (target.low + target.high)[target.rows(row)],
        )
        cbc = solve_exact(a, b, cost, solver="cbc")
        assert diagnostics[row]["cost"] == pytest.approx(cbc.value, rel=1e-7, abs=1e-9)


def test_unit_weights_reproduce_each_paint_exactly(tables, two):
    material, _ = two
    for paint, weights in ((0, (1.0, 0.0)), (1, (0.0, 1.0))):
        low, high = realise_corners(material, weights)
        table = tables[paint]
        for row in range(material.num_rows):
            merged, boxes = _grouped(material, low, high, material.sources[:, paint], row)
            own = table.rows(row)
            assert sorted(merged) == list(range(own.stop - own.start))
            np.testing.assert_allclose(
                [merged[i] for i in sorted(merged)], table.probabilities[own], atol=1e-12
            )
            for cluster, (lo, hi, _) in boxes.items():
                np.testing.assert_array_equal(lo, table.low[own][cluster])
                np.testing.assert_array_equal(hi, table.high[own][cluster])


def test_unit_weight_reconstruction_matches_the_paint(statistics, two):
    """The realised textures at (1, 0) rebuild the source paint's slice (same random texture)."""
    material, _ = two
    paint = statistics[0]
    realiser = FlakeRealiser(material, paint.random, paint.offsets, paint.inverse_cdf.shape[1])
    realised = realiser.realise((1.0, 0.0))
    original = reconstruct_slice(paint, 2)
    mixed = reconstruct_slice(realised, 2)
    # identical except where a random value sits on a CDF step that rounds differently
    assert np.mean(np.all(original == mixed, axis=-1)) > 0.999


def test_halfway_boxes_lie_between_their_parents(two):
    material, _ = two
    low, high = realise_corners(material, (0.5, 0.5))
    expected_low = 0.5 * material.corners[:, 0, 0] + 0.5 * material.corners[:, 1, 0]
    np.testing.assert_allclose(low, expected_low, atol=1e-12)
    assert np.all(high >= low)


@pytest.mark.parametrize("weights", [(1.25, -0.25), (-0.25, 1.25), (3.0, -2.0), (-1.5, 2.5)])
def test_extrapolated_realisations_stay_valid(statistics, two, weights):
    material, _ = two
    low, high = realise_corners(material, weights)
    assert np.isfinite(low).all() and np.isfinite(high).all()
    assert np.all(low <= high) and np.all(low[:, 0] >= 0)
    paint = statistics[0]
    realiser = FlakeRealiser(material, paint.random, paint.offsets, paint.inverse_cdf.shape[1])
    colors = reconstruct_slice(realiser.realise(weights), 1)
    lab = linear_rgb_to_lab(colors.reshape(-1, 3))
    assert np.isfinite(colors).all() and lab[:, 0].min() >= -1e-9


def test_modes_move_only_their_channels(two):
    material, _ = two
    full = realise_corners(material, (0.5, 0.5), "full")
    source = realise_corners(material, (1.0, 0.0), "full")
    lightness = realise_corners(material, (0.5, 0.5), "lightness")
    hue = realise_corners(material, (0.5, 0.5), "hue")
    no_hue = realise_corners(material, (0.5, 0.5), "no_hue")
    for corner in range(2):
        np.testing.assert_array_equal(lightness[corner][:, 0], full[corner][:, 0])
        np.testing.assert_array_equal(lightness[corner][:, 1:], source[corner][:, 1:])
        np.testing.assert_array_equal(hue[corner][:, 0], source[corner][:, 0])
        np.testing.assert_array_equal(hue[corner][:, 1:], full[corner][:, 1:])
        np.testing.assert_array_equal(no_hue[corner][:, 0], full[corner][:, 0])
        assert np.all(no_hue[corner][:, 1:] == 0)


@pytest.mark.parametrize("count", [3, 5])
def test_more_paints_hold_every_marginal_and_unit_weights_reproduce_each(request, count):
    tables = request.getfixturevalue("tables" if count == 3 else "five_tables")
    material, steps = request.getfixturevalue("three" if count == 3 else "five")
    assert material.num_paints == count and len(steps) == count - 1
    for paint in range(count):
        weights = np.eye(count)[paint]
        low, high = realise_corners(material, weights)
        for row in range(0, material.num_rows, 5):
            merged, boxes = _grouped(material, low, high, material.sources[:, paint], row)
            own = tables[paint].rows(row)
            np.testing.assert_allclose(
                [merged.get(i, 0.0) for i in range(own.stop - own.start)],
                tables[paint].probabilities[own],
                atol=1e-12,
            )
            for cluster, (lo, hi, _) in boxes.items():
                np.testing.assert_array_equal(lo, tables[paint].low[own][cluster])
                np.testing.assert_array_equal(hi, tables[paint].high[own][cluster])
    for step in steps[1:]:
        for entry in step:
            assert entry["interpolatable_clusters"] <= entry["vertex_bound"]


def test_second_step_matches_the_halfway_realisation(tables, two, three):
    """§3.4.3: the third paint is matched against the first two realised at ½, ½."""
    material, _ = two
    again, diagnostics = add_paint(material, tables[2])
    np.testing.assert_array_equal(again.probabilities, three[0].probabilities)
    row = 4
    centres = material.centres(np.array([0.5, 0.5]))
    rows = slice(int(material.row_offsets[row]), int(material.row_offsets[row + 1]))
    third = tables[2]
    cost = cdist(centres[rows], (0.5 * (third.low + third.high))[third.rows(row)])
    expected = solve_exact(
        material.probabilities[rows], third.probabilities[third.rows(row)], cost
    ).value
    assert diagnostics[row]["cost"] == pytest.approx(expected, rel=1e-12)


def test_weights_are_checked():
    with pytest.raises(ValueError, match="sum of 1"):
        checked_weights([0.5, 0.6], 2)
    with pytest.raises(ValueError, match="one per paint"):
        checked_weights([1.0], 2)
    with pytest.raises(ValueError, match="mode"):
        realise_corners(single_paint_material(), (1.0,), "sparkle")


def single_paint_material():
    table = ClusterTable(
        np.array([0, 1]),
        np.array([4]),
        np.array([1.0]),
        np.zeros((1, 3)),
        np.ones((1, 3)),
        [(1, 1)],
        1,
    )
    return single_paint(table)


def test_mixing_refuses_other_slice_layouts(tables, statistics, measured):
    other = paint_statistics(measured[1].flakes, levels=2).table()
    with pytest.raises(ValueError, match="mip sizes"):
        interpolatable_flakes([tables[0], other])


def _analytic(paint):
    return AnalyticParameters(
        paint.diffuse, paint.lobes, paint.clearcoat_ior, paint.color_table.astype(np.float64)
    )


def test_analytic_parameters_at_unit_weights_are_the_paints(measured):
    paints = [_analytic(paint) for paint in measured[:2]]
    for index, weights in enumerate(((1.0, 0.0), (0.0, 1.0))):
        mixed, clamped = mix_analytic(paints, weights)
        assert clamped == []
        assert mixed.diffuse == paints[index].diffuse
        np.testing.assert_array_equal(mixed.lobes, paints[index].lobes)
        np.testing.assert_array_equal(mixed.color_table, paints[index].color_table)


def test_extrapolated_analytic_parameters_are_clamped_valid(measured):
    paints = [_analytic(paint) for paint in measured[:2]]
    mixed, clamped = mix_analytic(paints, (-4.0, 5.0))
    assert mixed.diffuse >= 0 and mixed.clearcoat_ior >= 1
    assert np.all(mixed.lobes[:, 0] >= 0) and np.all(mixed.lobes[:, 1] > 0)
    assert np.all((mixed.lobes[:, 2] >= 0) & (mixed.lobes[:, 2] <= 1))
    assert np.all(mixed.color_table >= 0) and np.isfinite(mixed.color_table).all()
    halfway, _ = mix_analytic(paints, (0.5, 0.5))
    assert halfway.diffuse == pytest.approx(0.5 * (paints[0].diffuse + paints[1].diffuse))
    assert isinstance(clamped, list)


def test_analytic_mixing_refuses_other_lobe_counts(measured):
    paints = [_analytic(paint) for paint in measured[:2]]
    fewer = AnalyticParameters(
        paints[1].diffuse, paints[1].lobes[:2], paints[1].clearcoat_ior, paints[1].color_table
    )
    with pytest.raises(ValueError, match="lobes"):
        mix_analytic([paints[0], fewer], (0.5, 0.5), ["brown", "blue"])


@pytest.mark.parametrize(
    ("weights", "mode"),
    [((0.3, 0.7), "full"), ((1.5, -0.5), "full"), ((-0.25, 1.25), "lightness"),
     ((0.5, 0.5), "hue"), ((1.25, -0.25), "no_hue")],
)  # fmt: skip
def test_texture_realisation_equals_the_reference_boxes(statistics, two, weights, mode):
    """The fast float32 texture path lays out exactly the boxes of realise_corners."""
    material, _ = two
    paint = statistics[0]
    realiser = FlakeRealiser(material, paint.random, paint.offsets, paint.inverse_cdf.shape[1])
    low, high = realise_corners(material, weights, mode)
    texture = realiser.box_corners(weights, mode)
    for row in (0, 5, material.num_rows - 1):
        rows = slice(int(material.row_offsets[row]), int(material.row_offsets[row + 1]))
        count = rows.stop - rows.start
        np.testing.assert_allclose(texture[row, 0 : 2 * count : 2], low[rows], atol=1e-4)
        np.testing.assert_allclose(texture[row, 1 : 2 * count : 2], high[rows], atol=1e-4)
        assert np.all(texture[row, 2 * count :] == 0)
    again = np.full_like(texture, np.nan)
    assert realiser.box_corners(weights, mode, out=again) is again
    np.testing.assert_array_equal(again, texture)
