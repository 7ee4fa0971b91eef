"""Self-contained HTML viewer pages: ``otmorph/web/``'s page, a body, its script and its data.

A page needs no server and no network: its script, style and data are
written into the file. The data are one JSON document in a
``<script type="application/json">`` element; arrays in it are
``{"dtype", "shape", "data"}`` with ``data`` the little-endian bytes in
base64 (``unpack`` in ``web/common.js`` reads them back). The bytes depend
only on the inputs (no time stamps, no paths of this machine).
"""

from __future__ import annotations

import base64
import json
import re
from pathlib import Path

import numpy as np

from otmorph.io.artifacts import write_bytes

WEB = Path(__file__).resolve().parents[1] / "web"
PLACEHOLDER = re.compile(r"\{\{(\w+)\}\}")
PAGE_DTYPES = ("float32", "float64", "uint8", "uint16", "int32")


def packed_array(array: np.ndarray) -> dict:
    """``array`` as the page reads it: dtype, shape and base64 of its little-endian bytes."""
    array = np.asarray(array)
    if array.dtype.name not in PAGE_DTYPES:
        raise ValueError(f"array: expected one of {PAGE_DTYPES}, received dtype {array.dtype.name}")
    data = np.ascontiguousarray(array, dtype=array.dtype.newbyteorder("<")).tobytes()
    return {
        "dtype": array.dtype.name,
        "shape": list(array.shape),
        "data": base64.b64encode(data).decode("ascii"),
    }


def viewer_html(page: str, title: str, subtitle: str, document: dict) -> str:
    """The HTML of viewer ``page`` (``"paint_viewer"`` or ``"plant_viewer"``) with ``document``.

    Parameters
    ----------
    page : str
        The stem of the page's body ``web/<page>.html`` and its script ``web/<page>.js``,
        which go into ``web/page.html``.
    title, subtitle : str
        Shown as the page's heading (HTML-escaped here).
    document : dict
        JSON-serialisable; arrays already :func:`packed_array`.
    """
    template = (WEB / "page.html").read_text(encoding="utf-8")
    # "<" written as \u003c: no "</script>" can end the data element early
    data = json.dumps(document, sort_keys=True, separators=(",", ":"), ensure_ascii=True)
    parts = {
        "title": _escape(title),
        "subtitle": _escape(subtitle),
        "style": (WEB / "viewer.css").read_text(encoding="utf-8"),
        "body": (WEB / f"{page}.html").read_text(encoding="utf-8"),
        "common_js": (WEB / "common.js").read_text(encoding="utf-8"),
        "page_js": (WEB / f"{page}.js").read_text(encoding="utf-8"),
        "data": data.replace("<", "\\u003c"),
    }
    missing = sorted(set(parts) - set(PLACEHOLDER.findall(template)))
    if missing:
        raise ValueError(f"web/page.html: expected the placeholders {missing}")
    # one pass over the template: nothing inserted is read as a placeholder again
    return PLACEHOLDER.sub(lambda match: parts[match.group(1)], template)


def write_viewer_page(path: str | Path, page: str, title: str, subtitle: str, document: dict):
    """Write :func:`viewer_html` atomically to ``path``."""
    write_bytes(path, viewer_html(page, title, subtitle, document).encode("utf-8"))


def _escape(text: str) -> str:
    return text.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")


__all__ = ["PAGE_DTYPES", "packed_array", "viewer_html", "write_viewer_page"]
