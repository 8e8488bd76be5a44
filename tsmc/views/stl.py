"""STL meshes for the replay, with the facet normals that some files leave zero computed.

three.js lights a facet by its normal: a file that leaves them zero (the UR5's collision
meshes do) renders as a black silhouette. ASCII files are converted to binary.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from meshcat.geometry import MeshGeometry

_STL_FACET = np.dtype([("normal", "<f4", 3), ("vertices", "<f4", (3, 3)), ("attribute", "<u2")])


def _stl_geometry(path: str) -> MeshGeometry:
    """An STL mesh for meshcat, with every zero facet normal computed from its vertices.

    three.js lights a facet by its normal: a file that leaves them zero (the UR5's
    collision meshes do) renders as a black silhouette. ASCII files are converted to binary.
    """
    import umsgpack
    from meshcat.geometry import MeshGeometry, threejs_type

    data = _stl_with_normals(Path(path).read_bytes())
    _, extcode = threejs_type(np.uint8)
    return MeshGeometry(umsgpack.Ext(extcode, data), "stl")


def _stl_with_normals(data: bytes) -> bytes:
    """Binary STL of ``data`` (binary or ASCII STL) with zero facet normals computed."""
    count = int.from_bytes(data[80:84], "little") if len(data) >= 84 else -1
    if count >= 0 and len(data) == 84 + 50 * count:
        header = data[:84]
        facets = np.frombuffer(data, dtype=_STL_FACET, count=count, offset=84).copy()
    else:
        numbers = re.findall(rb"vertex\s+(\S+)\s+(\S+)\s+(\S+)", data)
        try:
            vertices = np.array(numbers, dtype=float).reshape(-1, 3, 3)
        except ValueError:  # not an STL we can read: three.js's loader decides
            return data
        header = b"tsmc: from ASCII STL".ljust(80, b" ") + len(vertices).to_bytes(4, "little")
        facets = np.zeros(len(vertices), dtype=_STL_FACET)
        facets["vertices"] = vertices
    v = facets["vertices"].astype(float)
    normals = np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0])
    length = np.linalg.norm(normals, axis=1)
    missing = (np.linalg.norm(facets["normal"], axis=1) < 1e-6) & (length > 0)
    facets["normal"][missing] = normals[missing] / length[missing, None]
    return header + facets.tobytes()
