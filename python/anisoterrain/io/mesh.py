"""Triangle meshes of a DEM: Wavefront ``.obj`` and binary glTF 2.0 ``.glb`` (write-only).

One vertex per DEM node kept, in meters; two triangles per grid cell, split along the same
diagonal everywhere (the paper's triangle net): with a = (r, c), b = (r, c+1), c' = (r+1, c),
d = (r+1, c+1), the triangles are (a, b, d) and (a, d, c'), counter-clockwise seen from above,
so their normals point up. ``decimate=k`` keeps every k-th row and column and always the last
one, so the mesh covers the whole DEM and neighbouring tiles still share their edges:
``ceil((n - 1) / k) + 1`` points along a side of n. Nodes with a NaN height are left out with
every triangle that touches them.

Axes: glTF is y-up by definition (x east, y up, z = -north, meters); the OBJ follows the same
convention by default (what Blender, Unity and most viewers assume) or, with ``up="z"``,
writes x east, y north, z up. The glTF vertices are stored as float32 relative to the first
node, which the node's translation (kept in double precision in the JSON) puts back in place,
so large projected coordinates lose no precision.

References
----------
Wavefront OBJ, "Appendix B1. Object Files" of the Advanced Visualizer manual.
glTF 2.0 specification, Khronos Group (2021), sections 3.6 (buffers, accessors), 3.7
(geometry) and 4.4 (the GLB container).
"""

from __future__ import annotations

import numpy as np

from .._shared.errors import AnisoterrainError
from .._shared.validate import check_int
from ._atomic import atomic_outputs
from ._raster import attrs_to_json, plain_attrs

__all__ = ["decimated_indices", "grid_mesh", "write_glb", "write_obj"]


def decimated_indices(n, k):
    """Indices 0, k, 2k, ... and n - 1 (once): the kept rows or columns of a side of n."""
    kept = np.arange(0, n, k)
    return kept if kept[-1] == n - 1 else np.append(kept, n - 1)


def grid_mesh(raster, decimate=1):
    """Vertices ``(N, 3)`` as (x east, y north, height) in meters and triangles ``(M, 3)``.

    Triangles index the vertices from 0; see the module notes for their order and orientation.
    """
    k = check_int("decimate", decimate, minimum=1)
    rows, cols = raster.shape
    ri, ci = decimated_indices(rows, k), decimated_indices(cols, k)
    heights = np.asarray(raster.heights)[np.ix_(ri, ci)]
    valid = np.isfinite(heights)
    index = np.full(heights.shape, -1, dtype=np.int64)
    index[valid] = np.arange(int(valid.sum()))
    yy, xx = np.meshgrid(raster.y[ri], raster.x[ci], indexing="ij")
    vertices = np.column_stack([xx[valid], yy[valid], heights[valid]])
    a, b = index[:-1, :-1], index[:-1, 1:]
    c, d = index[1:, :-1], index[1:, 1:]
    faces = np.stack([np.stack([a, b, d], -1), np.stack([a, d, c], -1)], axis=-2).reshape(-1, 3)
    faces = faces[(faces >= 0).all(axis=1)]
    return vertices, faces


def _value_format(dtype):
    """Enough digits to read a height back bit for bit (9 for float32, 17 for float64)."""
    return "%.9g" if np.dtype(dtype).itemsize <= 4 else "%.17g"


def _write_rows(out, fmt, table, block=65536):
    """Write ``fmt % row`` for each row of ``table``, a block of rows per string operation
    (about 3 times faster than :func:`numpy.savetxt`, which formats row by row)."""
    for start in range(0, len(table), block):
        part = table[start : start + block]
        out.write(((fmt + "\n") * len(part)) % tuple(part.ravel().tolist()))


def write_obj(path, raster, *, force=False, decimate=1, up="y"):
    """Write a Wavefront OBJ of the DEM (``up="y"``: x, height, -y; ``up="z"``: x, y, height)."""
    if up not in ("y", "z"):
        raise AnisoterrainError(f"up must be 'y' or 'z', got {up!r}")
    vertices, faces = grid_mesh(raster, decimate)
    z_format = _value_format(np.asarray(raster.heights).dtype)
    if up == "y":
        columns = (vertices[:, 0], vertices[:, 2], -vertices[:, 1])
        fmt = f"v %.12g {z_format} %.12g"
        axes = "x east, y up, z south"
    else:
        columns = (vertices[:, 0], vertices[:, 1], vertices[:, 2])
        fmt = f"v %.12g %.12g {z_format}"
        axes = "x east, y north, z up"
    with atomic_outputs([path], force=force) as (tmp,):
        with open(tmp, "w", encoding="utf-8", newline="\n") as out:
            out.write(f"# anisoterrain DEM mesh, meters, {axes}; {len(vertices)} vertices, {len(faces)} triangles\n")
            out.write(f"# attrs: {attrs_to_json(raster.attrs)}\n")
            out.write(f"o {raster.name}\n")
            _write_rows(out, fmt, np.column_stack(columns))
            _write_rows(out, "f %d %d %d", faces + 1)


# glTF constants (specification section 5)
_FLOAT, _UNSIGNED_INT = 5126, 5125
_ARRAY_BUFFER, _ELEMENT_ARRAY_BUFFER = 34962, 34963
_TRIANGLES = 4
_GLB_LIMIT = 2**32 - 1


def write_glb(path, raster, *, force=False, decimate=1):
    """Write a binary glTF 2.0 (``.glb``) of the DEM through pygltflib; see the module notes."""
    import pygltflib as gl

    vertices, faces = grid_mesh(raster, decimate)
    if len(faces) == 0:
        raise AnisoterrainError("the DEM has no cell with four finite corners: a glTF mesh needs at least one triangle")
    origin = np.array([raster.x0, 0.0, -raster.y0])
    local = np.column_stack([vertices[:, 0], vertices[:, 2], -vertices[:, 1]]) - origin
    positions = local.astype("<f4")
    indices = faces.astype("<u4").ravel()
    pos_bytes, idx_bytes = positions.tobytes(), indices.tobytes()  # both multiples of 4 bytes
    if len(pos_bytes) + len(idx_bytes) + 2**16 > _GLB_LIMIT:
        raise AnisoterrainError(
            f"the mesh needs {(len(pos_bytes) + len(idx_bytes)) / 2**30:.1f} GiB, over GLB's 4 GiB limit: "
            f"pass decimate > {decimate}"
        )
    node = gl.Node(mesh=0, name=raster.name)
    if origin.any():
        node.translation = [float(v) for v in origin]
    gltf = gl.GLTF2(
        asset=gl.Asset(version="2.0", generator="anisoterrain", extras={"attrs": plain_attrs(raster.attrs)}),
        scene=0,
        scenes=[gl.Scene(nodes=[0])],
        nodes=[node],
        meshes=[
            gl.Mesh(
                name=raster.name,
                primitives=[gl.Primitive(attributes=gl.Attributes(POSITION=0), indices=1, mode=_TRIANGLES)],
            )
        ],
        accessors=[
            gl.Accessor(
                bufferView=0,
                componentType=_FLOAT,
                count=len(positions),
                type="VEC3",
                min=[float(v) for v in positions.min(axis=0)],
                max=[float(v) for v in positions.max(axis=0)],
            ),
            gl.Accessor(
                bufferView=1,
                componentType=_UNSIGNED_INT,
                count=len(indices),
                type="SCALAR",
                min=[int(indices.min())],
                max=[int(indices.max())],
            ),
        ],
        bufferViews=[
            gl.BufferView(buffer=0, byteOffset=0, byteLength=len(pos_bytes), target=_ARRAY_BUFFER),
            gl.BufferView(buffer=0, byteOffset=len(pos_bytes), byteLength=len(idx_bytes), target=_ELEMENT_ARRAY_BUFFER),
        ],
        buffers=[gl.Buffer(byteLength=len(pos_bytes) + len(idx_bytes))],
    )
    gltf.set_binary_blob(pos_bytes + idx_bytes)
    with atomic_outputs([path], force=force) as (tmp,):
        gltf.save_binary(str(tmp))
