"""Viewer pages: packed arrays, the data element, determinism."""

import base64
import json
import re

import numpy as np
import pytest

from otmorph.io.viewer_pages import packed_array, viewer_html, write_viewer_page


def _data_element(html: str) -> dict:
    match = re.search(
        r'<script type="application/json" id="otmorph-data">(.*?)</script>', html, re.S
    )
    return json.loads(match.group(1))


@pytest.mark.parametrize("dtype", ["float32", "float64", "uint8", "uint16", "int32"])
def test_packed_arrays_read_back_bit_for_bit(rng, dtype):
    values = (rng.normal(size=(7, 3)) * 100).astype(dtype)
    packed = packed_array(values)
    assert packed["dtype"] == dtype and packed["shape"] == [7, 3]
    unpacked = np.frombuffer(
        base64.b64decode(packed["data"]), dtype=np.dtype(dtype).newbyteorder("<")
    )
    assert np.array_equal(unpacked.reshape(7, 3), values)


def test_an_unsupported_dtype_is_refused_by_name():
    with pytest.raises(ValueError, match=r"array: expected one of .* received dtype int64"):
        packed_array(np.zeros(3, dtype=np.int64))


def test_text_cannot_end_the_data_element_or_the_page(tmp_path):
    document = {"sequence": "</script><script>alert(1)</script>", "arrays": {}}
    html = viewer_html("plant_viewer", "<b>title</b>", "a & b", document)
    # exactly the page's own script elements close
    assert html.count("</script>") == 3
    assert _data_element(html) == document
    assert "&lt;b&gt;title&lt;/b&gt;" in html and "a &amp; b" in html
    # the same inputs give the same bytes
    write_viewer_page(tmp_path / "a.html", "plant_viewer", "t", "s", document)
    write_viewer_page(tmp_path / "b.html", "plant_viewer", "t", "s", document)
    assert (tmp_path / "a.html").read_bytes() == (tmp_path / "b.html").read_bytes()


def test_the_page_needs_nothing_from_the_network():
    html = viewer_html("paint_viewer", "t", "s", {"arrays": {}})
    assert not re.search(r"(src|href)\s*=\s*[\"']?(https?:)?//", html)
    assert "import(" not in html and "fetch(" not in html


def test_a_paint_the_shader_cannot_hold_is_refused_by_name():
    from otmorph.paints.analytic import AnalyticParameters
    from otmorph.paints.slice_grid import SliceGrid
    from otmorph.paints.statistics import FlakeTextures
    from otmorph.stages.viewers import paint_document

    grid = SliceGrid(1, 1, 1, (0, 1))
    textures = FlakeTextures(
        [(2, 2)], 1, np.ones((1, 1), np.float32), np.zeros((1, 4), np.int16),
        np.zeros((1, 2, 3), np.float32), np.zeros((4, 4), np.float32), np.zeros((3, 2)),
    )  # fmt: skip
    paint = AnalyticParameters(0.1, np.tile([[0.5, 0.1, 0.9]], (9, 1)), 1.5, np.ones((2, 2, 3)))
    with pytest.raises(ValueError, match=r"expected ≤ 8 lobes .* received 9"):
        paint_document(["p"], textures, textures.box_corners[None], [paint], grid, "full", [1.0])
    fitting = AnalyticParameters(0.1, paint.lobes[:3], 1.5, np.ones((2, 2, 3)))
    document = paint_document(
        ["p"], textures, textures.box_corners[None], [fitting], grid, "full", [1.0]
    )
    assert document["width"] == 1 and document["rows"] == 1
