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

__all__ = ["decimated_indices", "grid_mesh", "vertex_normals", "write_glb", "write_obj"]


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
_LINEAR, _LINEAR_MIPMAP_LINEAR, _CLAMP_TO_EDGE = 9729, 9987, 33071

#: Colour of the material (linear RGBA): a light grey that a texture multiplies.
BASE_COLOR = (0.8, 0.8, 0.8, 1.0)


def vertex_normals(raster, decimate=1):
    """Unit normals ``(N, 3)`` of the vertices of :func:`grid_mesh`, as (east, north, up).

    The normal of the surface ``z = h(x, y)`` is ``(-dh/dx, -dh/dy, 1) / sqrt(1 + |grad h|^2)``,
    with the gradient by central differences on the kept nodes (one-sided at the edges,
    :func:`numpy.gradient`); where a NaN neighbour leaves it undefined the normal points up.
    """
    k = check_int("decimate", decimate, minimum=1)
    rows, cols = raster.shape
    ri, ci = decimated_indices(rows, k), decimated_indices(cols, k)
    heights = np.asarray(raster.heights, dtype=np.float64)[np.ix_(ri, ci)]
    ys, xs = np.asarray(raster.y, dtype=np.float64)[ri], np.asarray(raster.x, dtype=np.float64)[ci]
    gy = np.gradient(heights, ys, axis=0) if len(ri) > 1 else np.zeros_like(heights)
    gx = np.gradient(heights, xs, axis=1) if len(ci) > 1 else np.zeros_like(heights)
    normals = np.stack([-gx, -gy, np.ones_like(heights)], axis=-1)
    normals[~np.isfinite(normals).all(axis=-1)] = (0.0, 0.0, 1.0)
    normals /= np.linalg.norm(normals, axis=-1, keepdims=True)
    return normals[np.isfinite(heights)]


def _texture_coordinates(vertices):
    """(u, v) in [0, 1] of each vertex: u east across the DEM, v from its north edge down, so an
    image of the DEM north-up (a hillshade, a splat map) drapes on it unturned (glTF's UV origin
    is the image's upper-left corner)."""
    x, y = vertices[:, 0], vertices[:, 1]
    span_x, span_y = max(np.ptp(x), 1e-300), max(np.ptp(y), 1e-300)
    return np.column_stack([(x - x.min()) / span_x, (y.max() - y) / span_y])


def _hillshade_png(raster):
    """The DEM's hillshade (sun from the north-west, 45 deg up) as 8-bit PNG bytes, north up."""
    import io

    from matplotlib.colors import LightSource
    from PIL import Image

    heights = np.asarray(raster.heights, dtype=np.float64)[::-1]  # rows from the north
    filled = np.where(np.isfinite(heights), heights, np.nanmean(heights))
    shade = LightSource(azdeg=315, altdeg=45).hillshade(filled, dx=raster.dx, dy=raster.dy)
    buffer = io.BytesIO()
    Image.fromarray(np.round(shade * 255).astype(np.uint8), mode="L").save(buffer, format="PNG")
    return buffer.getvalue()


def _texture_image(texture, raster):
    """``(bytes, mime type)`` of the texture: the hillshade, or a PNG or JPEG file."""
    from pathlib import Path

    if texture == "hillshade":
        return _hillshade_png(raster), "image/png"
    path = Path(texture)
    if not path.is_file():
        raise AnisoterrainError(f"texture must be 'hillshade' or a PNG or JPEG file, got {str(texture)!r}")
    data = path.read_bytes()
    if data.startswith(b"\x89PNG\r\n\x1a\n"):
        return data, "image/png"
    if data.startswith(b"\xff\xd8\xff"):
        return data, "image/jpeg"
    raise AnisoterrainError(f"texture must be 'hillshade' or a PNG or JPEG file, got {path.name} (neither)")


def _pad4(data):
    """``data`` padded with zeros to a multiple of 4 bytes (glTF's buffer view alignment)."""
    return data + b"\x00" * (-len(data) % 4)


def _mesh_arrays(raster, decimate):
    """The glTF vertex arrays (local y-up float32 positions, unit normals, UVs), the indices and
    the origin that the node's translation puts back."""
    vertices, faces = grid_mesh(raster, decimate)
    if len(faces) == 0:
        raise AnisoterrainError("the DEM has no cell with four finite corners: a glTF mesh needs at least one triangle")
    origin = np.array([raster.x0, 0.0, -raster.y0])
    positions = (np.column_stack([vertices[:, 0], vertices[:, 2], -vertices[:, 1]]) - origin).astype("<f4")
    up = vertex_normals(raster, decimate)
    normals = np.column_stack([up[:, 0], up[:, 2], -up[:, 1]]).astype("<f4")
    uvs = _texture_coordinates(vertices).astype("<f4")
    return (positions, normals, uvs), faces.astype("<u4").ravel(), origin


def _accessors_and_views(gl, arrays, indices):
    """One accessor (with its min and max) and buffer view per vertex array, then the indices'."""
    columns = [*arrays, indices[:, None]]
    kinds = [(_FLOAT, "VEC3", _ARRAY_BUFFER, float)] * 2 + [(_FLOAT, "VEC2", _ARRAY_BUFFER, float)]
    kinds.append((_UNSIGNED_INT, "SCALAR", _ELEMENT_ARRAY_BUFFER, int))
    accessors, views, offset = [], [], 0
    for array, (component, kind, target, number) in zip(columns, kinds):
        views.append(gl.BufferView(buffer=0, byteOffset=offset, byteLength=array.nbytes, target=target))
        accessors.append(
            gl.Accessor(
                bufferView=len(views) - 1,
                componentType=component,
                count=len(array),
                type=kind,
                min=[number(v) for v in array.min(axis=0)],
                max=[number(v) for v in array.max(axis=0)],
            )
        )
        offset += array.nbytes
    return accessors, views


def _material(gl, has_texture):
    """A matte, double-sided PBR material (metallic 0, roughness 1), textured when given one."""
    pbr = gl.PbrMetallicRoughness(baseColorFactor=list(BASE_COLOR), metallicFactor=0.0, roughnessFactor=1.0)
    if has_texture:
        pbr.baseColorTexture = gl.TextureInfo(index=0, texCoord=0)
    return gl.Material(name="terrain", pbrMetallicRoughness=pbr, doubleSided=True)


def write_glb(path, raster, *, force=False, decimate=1, texture=None):
    """Write a binary glTF 2.0 (``.glb``) of the DEM through pygltflib; see the module notes.

    The mesh has positions, unit vertex normals (:func:`vertex_normals`), texture coordinates
    (u east, v from the north edge) and a matte PBR material, so engines light it smoothly.
    ``texture`` drapes an image on it: ``"hillshade"`` (the DEM's, sun from the north-west) or
    the path of a PNG or JPEG (a splat map, an orthophoto) covering the DEM north-up; None: the
    material's grey alone.
    """
    import pygltflib as gl

    arrays, indices, origin = _mesh_arrays(raster, decimate)
    image = None if texture is None else _texture_image(texture, raster)
    blob = b"".join(a.tobytes() for a in arrays) + indices.tobytes()  # each a multiple of 4 bytes
    accessors, views = _accessors_and_views(gl, arrays, indices)
    if image is not None:
        views.append(gl.BufferView(buffer=0, byteOffset=len(blob), byteLength=len(image[0])))
        blob += _pad4(image[0])
    if len(blob) + 2**16 > _GLB_LIMIT:
        raise AnisoterrainError(
            f"the mesh needs {len(blob) / 2**30:.1f} GiB, over GLB's 4 GiB limit: pass decimate > {decimate}"
        )
    node = gl.Node(mesh=0, name=raster.name)
    if origin.any():
        node.translation = [float(v) for v in origin]
    attributes = gl.Attributes(POSITION=0, NORMAL=1, TEXCOORD_0=2)
    gltf = gl.GLTF2(
        asset=gl.Asset(version="2.0", generator="anisoterrain", extras={"attrs": plain_attrs(raster.attrs)}),
        scene=0,
        scenes=[gl.Scene(nodes=[0])],
        nodes=[node],
        meshes=[
            gl.Mesh(
                name=raster.name,
                primitives=[gl.Primitive(attributes=attributes, indices=3, mode=_TRIANGLES, material=0)],
            )
        ],
        materials=[_material(gl, image is not None)],
        accessors=accessors,
        bufferViews=views,
        buffers=[gl.Buffer(byteLength=len(blob))],
    )
    if image is not None:
        gltf.images = [gl.Image(bufferView=len(views) - 1, mimeType=image[1])]
        gltf.samplers = [
            gl.Sampler(magFilter=_LINEAR, minFilter=_LINEAR_MIPMAP_LINEAR, wrapS=_CLAMP_TO_EDGE, wrapT=_CLAMP_TO_EDGE)
        ]
        gltf.textures = [gl.Texture(sampler=0, source=0)]
    gltf.set_binary_blob(blob)
    with atomic_outputs([path], force=force) as (tmp,):
        gltf.save_binary(str(tmp))
