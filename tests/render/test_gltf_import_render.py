"""Imported glTF materials as the renderer shows them: one part per material with its base
colour, a base-colour texture sampled at the vertices, and framing at the default weights."""

from __future__ import annotations

import io
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "io"))
from test_gltf import Doc, add_node, write  # noqa: E402

from facer.io.gltf import load_gltf, read_gltf  # noqa: E402


def _png(rgb: np.ndarray) -> bytes:
    import imageio.v3 as iio

    buf = io.BytesIO()
    iio.imwrite(buf, rgb.astype(np.uint8), extension=".png")
    return buf.getvalue()


def _quad(doc, x0, material=None, uv=None):
    pts = np.array([[x0, 0, 0], [x0 + 0.1, 0, 0], [x0 + 0.1, 0.1, 0], [x0, 0.1, 0]], np.float32)
    attrs = {"POSITION": doc.acc(pts, "VEC3", bounds=True),
             "NORMAL": doc.acc(np.tile([0, 0, 1.0], (4, 1)).astype(np.float32), "VEC3")}
    if uv is not None:
        attrs["TEXCOORD_0"] = doc.acc(np.asarray(uv, np.float32), "VEC2")
    prim = {"attributes": attrs, "indices": doc.acc(np.array([0, 1, 2, 0, 2, 3], np.uint16),
                                                    "SCALAR", 5123)}
    if material is not None:
        prim["material"] = material
    doc.json["meshes"].append({"primitives": [prim]})
    return len(doc.json["meshes"]) - 1


def robot_doc():
    """Three quads: orange and black materials with meaningless names, and one textured with
    a 2x2 image (red, green / blue, white) whose texels each vertex samples."""
    doc = Doc()
    image = np.array([[[255, 0, 0], [0, 255, 0]], [[0, 0, 255], [255, 255, 255]]])
    data = _png(image)
    doc.json["images"] = [{"bufferView": doc.view(data), "mimeType": "image/png"}]
    doc.json["textures"] = [{"source": 0}]
    doc.json["materials"] = [
        {"name": "Material.001", "pbrMetallicRoughness": {"baseColorFactor": [1, 0.5, 0, 1]}},
        {"name": "Material.002", "pbrMetallicRoughness": {"baseColorFactor": [0.02, 0.02, 0.02, 1]}},
        {"name": "decal", "pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}},
    ]
    add_node(doc, _quad(doc, 0.0, 0))
    add_node(doc, _quad(doc, 0.2, 1))
    # glTF uv (0, 0) is the image's top left: texel (0, 0) red ... (1, 1) white
    uv = [[0.25, 0.25], [0.75, 0.25], [0.75, 0.75], [0.25, 0.75]]
    add_node(doc, _quad(doc, 0.4, 2, uv))
    return doc


def test_parts_per_material_colours_and_texture(tmp_path):
    path = write(tmp_path, robot_doc(), "robot.glb")
    face = read_gltf(path)
    assert list(face.parts) == ["skin", "material_002", "decal"]
    assert face.materials["skin"]["color"] == (1.0, 0.5, 0.0)
    assert face.materials["material_002"]["color"] == (0.02, 0.02, 0.02)
    np.testing.assert_allclose(face.vertex_colors[8:], [[1, 0, 0], [0, 1, 0], [1, 1, 1],
                                                        [0, 0, 1]])
    assert np.isnan(face.vertex_colors[:8]).all()
    character = load_gltf(path)
    np.testing.assert_allclose(character.mesh.materials["decal"]["vertex_colors"],
                               face.vertex_colors[8:])


def test_renderer_shows_the_file_colours(tmp_path):
    from facer.render.scene import Scene

    face = load_gltf(write(tmp_path, robot_doc(), "robot.glb"))
    with Scene(face, camera="front", size=(240, 80), aa="none") as scene:
        image = scene.render(face.evaluate()).astype(int)
    mid = image[40]
    col = {x: mid[x] for x in (40, 120, 200)}  # the centre of each quad
    assert col[40][0] > 150 and col[40][2] < 60, col[40]          # orange
    assert col[120].max() < 60, col[120]                            # black
    assert col[200].max() - col[200].min() < 120, col[200]          # texture: a blend of all


def test_framing_uses_the_default_weights(tmp_path):
    from facer.render.scene import Scene

    doc = Doc()
    pts = np.array([[0, 0, 0], [0.1, 0, 0], [0.1, 0.1, 0], [0, 0.1, 0]], np.float32)
    up = doc.acc(np.array([[0, 0, 0], [0, 0, 0], [0, 0.5, 0], [0, 0.5, 0]], np.float32), "VEC3",
                 bounds=True)
    doc.json["meshes"].append({"primitives": [{
        "attributes": {"POSITION": doc.acc(pts, "VEC3", bounds=True)},
        "indices": doc.acc(np.array([0, 1, 2, 0, 2, 3], np.uint16), "SCALAR", 5123),
        "targets": [{"POSITION": up}]}], "weights": [1.0], "extras": {"targetNames": ["tall"]}})
    add_node(doc, 0)
    face = load_gltf(write(tmp_path, doc, "tall.glb"))
    with Scene(face, camera="front", size=(64, 64), aa="none") as scene:
        framed = scene._framed
    assert framed[:, 1].max() > 50.0      # the top of the shape at its default weight (cm)


def test_a_texture_too_large_is_not_decoded(tmp_path, monkeypatch):
    import warnings

    from facer.io.gltf import GltfWarning
    from facer.io.gltf import textures

    monkeypatch.setattr(textures, "MAX_TEXTURE_VALUES", 11)    # the 2x2 RGB image holds 12
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        face = read_gltf(write(tmp_path, robot_doc(), "robot.glb"))
    assert face.vertex_colors is None
    assert any(issubclass(w.category, GltfWarning) and "2x2x3" in str(w.message)
               for w in caught), [str(w.message) for w in caught]
