"""Every scan format, its labels and colours, and the errors for bad scans."""

import numpy as np
import pytest
import trimesh

from otmorph.errors import InputFileError
from otmorph.io.ply import write_ply
from otmorph.io.scans import load_scan
from tests.conftest import TOMATO


@pytest.fixture
def cloud(rng):
    points = rng.normal(size=(200, 3)) * 10.0
    labels = rng.integers(0, 5, 200)
    colors = rng.random((200, 3)).astype(np.float32)
    return points, labels, colors


def test_ply_with_labels_and_colours(tmp_path, cloud):
    points, labels, colors = cloud
    write_ply(
        tmp_path / "s.ply",
        {
            "x": points[:, 0],
            "y": points[:, 1],
            "z": points[:, 2],
            "red": np.round(colors[:, 0] * 255).astype(np.uint8),
            "green": np.round(colors[:, 1] * 255).astype(np.uint8),
            "blue": np.round(colors[:, 2] * 255).astype(np.uint8),
            "label": labels.astype(np.int32),
        },
    )
    scan = load_scan(tmp_path / "s.ply", labels="column")
    np.testing.assert_array_equal(scan.points, points)
    np.testing.assert_array_equal(scan.labels, labels)
    np.testing.assert_allclose(scan.colors, colors, atol=0.5 / 255 + 1e-6)
    assert load_scan(tmp_path / "s.ply").labels is None  # labels: none ignores them


@pytest.mark.parametrize(("columns", "delimiter"), [(3, " "), (4, " "), (6, ","), (7, "\t")])
def test_text_columns(tmp_path, cloud, columns, delimiter):
    points, labels, colors = cloud
    table = {
        3: points,
        4: np.column_stack([points, labels]),
        6: np.column_stack([points, colors]),
        7: np.column_stack([points, colors, labels]),
    }[columns]
    path = tmp_path / "s.xyz"
    np.savetxt(path, table, delimiter=delimiter, header="x y z ...", fmt="%.17g")
    scan = load_scan(path, labels="column" if columns in (4, 7) else "none")
    np.testing.assert_array_equal(scan.points, points)
    if columns in (4, 7):
        np.testing.assert_array_equal(scan.labels, labels)
    assert (scan.colors is not None) == (columns in (6, 7))


def test_npy_npz_and_pcd(tmp_path, cloud):
    import open3d as o3d

    points, labels, colors = cloud
    np.save(tmp_path / "a.npy", np.column_stack([points, labels]))
    scan = load_scan(tmp_path / "a.npy", labels="column")
    np.testing.assert_array_equal(scan.labels, labels)
    np.savez(tmp_path / "b.npz", points=points, labels=labels, colors=colors)
    scan = load_scan(tmp_path / "b.npz", labels="column")
    np.testing.assert_array_equal(scan.points, points)
    np.testing.assert_array_equal(scan.colors, colors)
    pcd = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(points))
    o3d.io.write_point_cloud(str(tmp_path / "c.pcd"), pcd)
    np.testing.assert_allclose(load_scan(tmp_path / "c.pcd").points, points, rtol=1e-6)


@pytest.mark.parametrize("suffix", [".obj", ".stl", ".ply"])
def test_meshes_are_sampled_deterministically_on_the_surface(tmp_path, suffix):
    sphere = trimesh.creation.icosphere(subdivisions=3, radius=5.0)
    sphere.export(tmp_path / f"m{suffix}")
    first = load_scan(tmp_path / f"m{suffix}", mesh_samples=500, seed=3)
    second = load_scan(tmp_path / f"m{suffix}", mesh_samples=500, seed=3)
    assert first.points.shape == (500, 3)
    np.testing.assert_array_equal(first.points, second.points)
    radii = np.linalg.norm(first.points, axis=1)
    assert radii.max() <= 5.0 + 1e-9 and radii.min() > 4.9  # on the faceted sphere


def test_part_directory_labels_by_sorted_name(tmp_path, rng):
    parts = tmp_path / "day1"
    parts.mkdir()
    np.savetxt(parts / "b_leaf.xyz", rng.normal(size=(30, 3)))
    np.savetxt(parts / "a_stem.xyz", rng.normal(size=(20, 3)))
    scan = load_scan(parts, labels="parts")
    assert scan.label_names == ("a_stem", "b_leaf")
    np.testing.assert_array_equal(np.bincount(scan.labels), [20, 30])


def test_mesh_without_faces_is_refused(tmp_path):
    (tmp_path / "empty.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\n")
    with pytest.raises(InputFileError, match=r"empty\.obj.*no faces"):
        load_scan(tmp_path / "empty.obj")


@pytest.mark.parametrize(
    ("name", "content", "message"),
    [
        ("empty.xyz", "", "empty"),
        ("comments.xyz", "# only a comment\n\n", "no points"),
        ("nan.xyz", "1 2 3\nnan 2 3\n", "non-finite"),
        ("inf.txt", "1 2 3\n1 inf 3\n", "non-finite"),
        ("five.xyz", "1 2 3 4 5\n", "found 5"),
        ("two.xyz", "1 2\n", "found 2"),
        ("ragged.xyz", "1 2 3\n1 2 3 4\n", "differing column counts"),
        ("words.xyz", "1 2 x\n", "numeric"),
        ("float_label.xyz", "1 2 3 0.5\n", "non-integer"),
        ("scan.ptx", "1,2,3\n", "unsupported scan format"),
        ("only_counts.pts", "5\n7\n", "PTS file holds no points"),
        ("five.pts", "3\n1 2 3 4 5\n", "expected 3, 4, 6 or 7 PTS columns"),
        ("scan.las", "1 2 3\n", "not a readable LAS/LAZ file"),
        ("scan.e57", "1 2 3\n", "not a readable E57 file"),
    ],
)
def test_bad_scans_name_file_and_problem(tmp_path, name, content, message):
    (tmp_path / name).write_text(content)
    with pytest.raises(InputFileError, match=message) as error:
        load_scan(tmp_path / name, labels="column" if "label" in name else "none")
    assert name in str(error.value)


def test_missing_file_and_missing_label_column(tmp_path):
    with pytest.raises(InputFileError, match=r"absent\.ply: scan does not exist"):
        load_scan(tmp_path / "absent.ply")
    np.savetxt(tmp_path / "plain.xyz", np.ones((3, 3)))
    with pytest.raises(InputFileError, match="no label column"):
        load_scan(tmp_path / "plain.xyz", labels="column")
    with pytest.raises(InputFileError, match="labels: parts"):
        load_scan(tmp_path, labels="none")


@pytest.mark.skipif(not TOMATO.is_dir(), reason="shared/data/tomato4d is not present")
@pytest.mark.parametrize(
    ("name", "count"),
    [("03-05.xyz", 24795), ("03-06.xyz", 50000), ("03-08.ply", 179757), ("03-10.ply", 261379)],
)
def test_real_tomato_scans(name, count):
    scan = load_scan(TOMATO / name)
    assert scan.points.shape == (count, 3)
    assert np.isfinite(scan.points).all()
    extent = scan.points.max(axis=0) - scan.points.min(axis=0)
    assert 10 < extent.max() < 1000  # millimetres: a seedling, not metres or microns


def test_part_names_are_file_stems_through_ingest_align_and_segment(tmp_path, rng):
    from otmorph.io.artifacts import read_npz
    from otmorph.io.segmentation import segmentation_from_arrays
    from otmorph.stages.ingest import ingest_scan
    from otmorph.stages.plants import align_sequence, segment_scan

    scans = []
    for day, names in enumerate((["R1", "R2", "R3"], ["R1", "R10", "R2", "R3"])):
        directory = tmp_path / f"day{day}"
        directory.mkdir()
        for index, name in enumerate(names):
            np.savetxt(
                directory / f"{name}.xyz", rng.normal(size=(40, 3)) + np.array([0, 0, 3.0 * index])
            )
        ingest_scan(directory, "parts", 100, 0, tmp_path / f"s{day}.npz", tmp_path / f"s{day}.json")
        scans.append(tmp_path / f"s{day}.npz")
    assert read_npz(scans[1])["label_names"].tolist() == ["R1", "R10", "R2", "R3"]
    align_sequence(scans, "z", "none", 0, tmp_path / "aligned.npz", tmp_path / "aligned.json")
    settings = {"contact_distance": 10.0, "root": "R2"}
    segment_scan(
        tmp_path / "aligned.npz",
        1,
        "parts",
        "z",
        settings,
        tmp_path / "seg.npz",
        tmp_path / "seg.json",
        tmp_path / "seg.png",
    )
    segmentation = segmentation_from_arrays(read_npz(tmp_path / "seg.npz"))
    assert segmentation.label_names == ("R1", "R10", "R2", "R3")
    assert segmentation.label_names[segmentation.root] == "R2"


def test_an_intensity_column_is_no_label_unless_asked(tmp_path, rng):
    # the common LiDAR export "x y z intensity": a fourth column of reals
    table = np.column_stack([rng.normal(size=(50, 3)), rng.uniform(0, 1, 50)])
    np.savetxt(tmp_path / "lidar.xyz", table)
    scan = load_scan(tmp_path / "lidar.xyz")
    assert scan.labels is None
    np.testing.assert_array_equal(scan.points, table[:, :3])
    with pytest.raises(InputFileError, match=r"lidar\.xyz: label column holds non-integer"):
        load_scan(tmp_path / "lidar.xyz", labels="column")


@pytest.mark.parametrize("delimiter", [",", " "])
def test_a_header_row_is_skipped(tmp_path, rng, delimiter):
    points = rng.normal(size=(20, 3))
    np.savetxt(
        tmp_path / "h.txt", points, delimiter=delimiter, header=delimiter.join("xyz"), comments=""
    )
    np.testing.assert_array_equal(load_scan(tmp_path / "h.txt").points, points)


def test_words_below_the_first_line_are_refused_with_a_hint(tmp_path):
    (tmp_path / "w.xyz").write_text("x y z\n1 2 3\n4 5 6\nx y z\n7 8 9\n")
    with pytest.raises(InputFileError, match=r"w\.xyz: cannot read numeric columns.*header row"):
        load_scan(tmp_path / "w.xyz")
    (tmp_path / "only.xyz").write_text("x y z\n")
    with pytest.raises(InputFileError, match="a header row and no points"):
        load_scan(tmp_path / "only.xyz")


def test_named_columns_read_any_layout(tmp_path, cloud, rng):
    points, labels, colors = cloud
    intensity = rng.uniform(0, 4000, len(points))
    table = np.column_stack([labels, intensity, points[:, [2, 0, 1]], colors * 255, labels * 0])
    np.savetxt(tmp_path / "s.txt", table, fmt="%.17g")
    np.save(tmp_path / "s.npy", table)
    columns = ["label", "intensity", "z", "x", "y", "red", "green", "blue", "ignore"]
    for name in ("s.txt", "s.npy"):
        scan = load_scan(tmp_path / name, labels="column", columns=columns)
        np.testing.assert_array_equal(scan.points, points)
        np.testing.assert_array_equal(scan.labels, labels)
        np.testing.assert_allclose(scan.colors, colors, atol=1e-6)
    # the same file without names has 9 columns: refused, with the way out
    with pytest.raises(InputFileError, match=r"found 9; name them with the sequence's 'columns:'"):
        load_scan(tmp_path / "s.txt")


def test_named_columns_must_fit_the_file_and_make_sense(tmp_path, cloud):
    np.savetxt(tmp_path / "s.xyz", cloud[0])
    with pytest.raises(InputFileError, match=r"s.xyz: 'columns: \['x', 'y', 'z', 'label'\]' "):
        load_scan(tmp_path / "s.xyz", columns=["x", "y", "z", "label"])
    for columns, message in (
        (["x", "y", "q"], r"unknown column names \['q'\]"),
        (["x", "y", "y"], r"'y' is named 2 times"),
        (["x", "y", "intensity"], r"lacks \['z'\]"),
        (["x", "y", "z", "red"], r"names \['red'\] only; colours need red, green and blue"),
    ):
        with pytest.raises(ValueError, match=rf"columns: .*{message}"):
            load_scan(tmp_path / "s.xyz", columns=columns)


def test_a_header_row_of_names_says_what_the_columns_hold(tmp_path, cloud, rng):
    points, labels, colors = cloud
    intensity = rng.uniform(0, 4000, len(points))
    rgb = np.round(colors * 255)
    # CloudCompare's ASCII export, and a LiDAR table with the intensity first
    rows = [",".join(f"{v:.17g}" for v in row) for row in np.column_stack([points, rgb])]
    (tmp_path / "cc.txt").write_text("//X,Y,Z,R,G,B\n" + "\n".join(rows) + "\n")
    table = np.column_stack([intensity, points, labels, rng.random(len(points))])
    np.savetxt(
        tmp_path / "i.xyz", table, fmt="%.17g", header="intensity x y z class nx", comments=""
    )
    scan = load_scan(tmp_path / "cc.txt")
    np.testing.assert_allclose(scan.points, points, rtol=1e-15)
    np.testing.assert_allclose(scan.colors, rgb / 255, atol=1e-6)
    scan = load_scan(tmp_path / "i.xyz", labels="column")
    np.testing.assert_array_equal(scan.points, points)  # not the intensity as x
    np.testing.assert_array_equal(scan.labels, labels)
    # the config's columns win over the header's names
    named = load_scan(tmp_path / "i.xyz", columns=["ignore", "y", "x", "z", "ignore", "ignore"])
    np.testing.assert_array_equal(named.points, points[:, [1, 0, 2]])
    # names that are not x y z, or do not fit the columns, leave the count to decide
    np.savetxt(tmp_path / "n.xyz", points, header="a b c", comments="")
    np.testing.assert_array_equal(load_scan(tmp_path / "n.xyz").points, points)


@pytest.mark.parametrize(("suffix", "delimiter"), [(".csv", ","), (".csv", ";"), (".asc", "\t")])
def test_csv_and_ascii_tables_with_any_common_delimiter(tmp_path, cloud, suffix, delimiter):
    points = cloud[0]
    np.savetxt(tmp_path / f"s{suffix}", points, fmt="%.17g", delimiter=delimiter,
               header=delimiter.join("XYZ"), comments="")  # fmt: skip
    np.testing.assert_array_equal(load_scan(tmp_path / f"s{suffix}").points, points)


def test_leica_pts_blocks_with_intensity_and_colours(tmp_path, cloud, rng):
    points, _, colors = cloud
    rgb = np.round(colors * 255)
    intensity = rng.integers(-2048, 2047, len(points))
    half = len(points) // 2
    lines = []
    for block in (slice(0, half), slice(half, None)):  # two scans, each after its count
        lines.append(str(len(points[block])))
        for row in np.column_stack([points, intensity, rgb])[block]:
            lines.append(" ".join(f"{value:.17g}" for value in row))
    (tmp_path / "s.pts").write_text("\n".join(lines) + "\n")
    scan = load_scan(tmp_path / "s.pts")
    np.testing.assert_array_equal(scan.points, points)
    np.testing.assert_allclose(scan.colors, rgb / 255, atol=1e-6)  # not the intensity
