"""Segmentations as artifact arrays, and back."""

from __future__ import annotations

import numpy as np

from otmorph.plants.segment import Segmentation


def segmentation_arrays(segmentation: Segmentation) -> dict[str, np.ndarray]:
    """The arrays of a segmentation artifact (``segments``, ``parents``, ``source_labels``, ...).

    Labelled scans add ``label_names`` (S,) str, the name of every segment's label.
    """
    names = {}
    if segmentation.label_names is not None:
        names["label_names"] = np.array(segmentation.label_names, dtype=str)
    return {
        **names,
        "segments": segmentation.point_segments.astype(np.int64),
        "parents": segmentation.parents.astype(np.int64),
        "source_labels": segmentation.source_labels.astype(np.int64),
        "root": np.array(segmentation.root, dtype=np.int64),
        "virtual_root": np.array(segmentation.virtual_root),
    }


def segmentation_from_arrays(arrays: dict[str, np.ndarray]) -> Segmentation:
    return Segmentation(
        point_segments=arrays["segments"].astype(np.int64),
        parents=arrays["parents"].astype(np.int64),
        root=int(arrays["root"]),
        virtual_root=bool(arrays["virtual_root"]),
        source_labels=arrays["source_labels"].astype(np.int64),
        label_names=(
            tuple(str(name) for name in arrays["label_names"].tolist())
            if "label_names" in arrays
            else None
        ),
    )
