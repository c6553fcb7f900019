"""glTF 2.0: reading hand-built files with every accessor form, writing GLBs that follow the
specification, and the export -> import round trip of targets and curves."""

from __future__ import annotations

import base64
import json
import struct
import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gltf_consumers import assert_valid

from facer.channel import Channel
from facer.errors import FormatError, UnknownNameError
from facer.io import gltf
from facer.io.gltf import GltfWarning, WeightsAnimation, load_gltf, read_gltf, write_glb


# -- a tiny glTF writer for hand-built test files -----------------------------------------
class Doc:
    """Builds a glTF document and its binary buffer, one accessor at a time."""

    def __init__(self):
        self.blob = bytearray()
        self.json = {"asset": {"version": "2.0"}, "accessors": [], "bufferViews": [],
                     "buffers": [], "meshes": [], "nodes": [], "scenes": [{"nodes": []}],
                     "scene": 0}

    def view(self, data: bytes, stride=None) -> int:
        self.blob += b"\0" * (-len(self.blob) % 4)
        v = {"buffer": 0, "byteOffset": len(self.blob), "byteLength": len(data)}
        if stride:
            v["byteStride"] = stride
        self.blob += data
        self.json["bufferViews"].append(v)
        return len(self.json["bufferViews"]) - 1

    def acc(self, array, kind, ctype=5126, normalized=False, view=None, offset=0, count=None,
            bounds=False):
        arr = np.asarray(array)
        if view is None:
            view = self.view(arr.astype(gltf.COMPONENT_TYPES[ctype]).tobytes())
        a = {"bufferView": view, "componentType": ctype, "count": count or len(arr),
             "type": kind, "byteOffset": offset}
        if normalized:
            a["normalized"] = True
        if bounds:
            a["min"] = np.asarray(array, float).reshape(len(arr), -1).min(0).tolist()
            a["max"] = np.asarray(array, float).reshape(len(arr), -1).max(0).tolist()
        self.json["accessors"].append(a)
        return len(self.json["accessors"]) - 1

    def sparse(self, count, indices, values, base=None, kind="VEC3", ctype=5126, itype=5123):
        idx_view = self.view(np.asarray(indices, gltf.COMPONENT_TYPES[itype]).tobytes())
        val_view = self.view(np.asarray(values, gltf.COMPONENT_TYPES[ctype]).tobytes())
        a = {"componentType": ctype, "count": count, "type": kind,
             "sparse": {"count": len(indices),
                        "indices": {"bufferView": idx_view, "componentType": itype},
                        "values": {"bufferView": val_view}}}
        if base is not None:
            a["bufferView"] = base
        self.json["accessors"].append(a)
        return len(self.json["accessors"]) - 1

    def glb(self) -> bytes:
        self.blob += b"\0" * (-len(self.blob) % 4)
        doc = dict(self.json)
        doc["buffers"] = [{"byteLength": len(self.blob)}]
        text = json.dumps(doc).encode()
        text += b" " * (-len(text) % 4)
        total = 12 + 8 + len(text) + 8 + len(self.blob)
        return (struct.pack("<4sII", b"glTF", 2, total) + struct.pack("<II", len(text), 0x4E4F534A)
                + text + struct.pack("<II", len(self.blob), 0x004E4942) + bytes(self.blob))

    def gltf_text(self, bin_name=None) -> str:
        doc = dict(self.json)
        if bin_name:
            doc["buffers"] = [{"byteLength": len(self.blob), "uri": bin_name}]
        else:
            uri = "data:application/octet-stream;base64," + base64.b64encode(self.blob).decode()
            doc["buffers"] = [{"byteLength": len(self.blob), "uri": uri}]
        return json.dumps(doc)


CM = 100.0  # facer centimetres per glTF metre
QUAD = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], np.float32)
QUAD_TRI = np.array([0, 1, 2, 0, 2, 3], np.uint16)


def quad_mesh(doc, targets, names=None, weights=None, normals=True, interleave=False, name=None):
    """A quad primitive; targets: list of {"POSITION": acc, "NORMAL": acc}."""
    if interleave:  # POSITION and NORMAL in one view with byteStride 24
        inter = np.hstack([QUAD, np.tile([0, 0, 1], (4, 1))]).astype(np.float32)
        view = doc.view(inter.tobytes(), stride=24)
        pos = doc.acc(QUAD, "VEC3", view=view, offset=0, count=4, bounds=True)
        nrm = doc.acc(None or np.zeros((4, 3)), "VEC3", view=view, offset=12, count=4)
    else:
        pos = doc.acc(QUAD, "VEC3", bounds=True)
        nrm = doc.acc(np.tile([0, 0, 1.0], (4, 1)).astype(np.float32), "VEC3")
    attrs = {"POSITION": pos}
    if normals:
        attrs["NORMAL"] = nrm
    prim = {"attributes": attrs, "indices": doc.acc(QUAD_TRI, "SCALAR", 5123),
            "targets": targets}
    mesh = {"primitives": [prim]}
    if name:
        mesh["name"] = name
    if names:
        mesh["extras"] = {"targetNames": names}
    if weights is not None:
        mesh["weights"] = weights
    doc.json["meshes"].append(mesh)
    return len(doc.json["meshes"]) - 1


def add_node(doc, mesh, root=True, **fields):
    doc.json["nodes"].append({"mesh": mesh, **fields})
    i = len(doc.json["nodes"]) - 1
    if root:
        doc.json["scenes"][0]["nodes"].append(i)
    return i


def write(tmp_path, doc, name="face.glb"):
    path = tmp_path / name
    path.write_bytes(doc.glb())
    return path


# -- reading ------------------------------------------------------------------------------
def test_accessor_forms_sparse_normalized_stride_and_zero_targets(tmp_path):
    doc = Doc()
    dense = doc.acc(np.array([[0, 0, 0], [0, 0, 0], [0, 0.5, 0], [0, 0, 0]], np.float32), "VEC3",
                    bounds=True)
    sparse = doc.sparse(4, [1, 3], [[0.25, 0, 0], [0, 0, -1]])                  # no base view
    base = doc.view(np.full((4, 3), 0.125, np.float32).tobytes())
    sparse_on_base = doc.sparse(4, [0], [[1, 1, 1]], base=base)                  # base + edits
    # normalized signed shorts: 16383 / 32767 ~ 0.5; -32768 clamps to -1
    quant = doc.acc(np.array([[16383, 0, 0], [0, -32768, 0], [0, 0, 0], [0, 0, 32767]], np.int16),
                    "VEC3", ctype=5122, normalized=True)
    zero = doc.acc(np.zeros((4, 3), np.float32), "VEC3", bounds=True)
    m = quad_mesh(doc, [{"POSITION": dense}, {"POSITION": sparse}, {"POSITION": sparse_on_base},
                        {"POSITION": quant}, {"POSITION": zero}],
                  names=["jawOpen", "sparse", "onBase", "quant", "empty"],
                  weights=[0, 0.5, 0, 0, 0], interleave=True)
    add_node(doc, m)
    face = read_gltf(write(tmp_path, doc))
    assert face.target_names == ("jawOpen", "sparse", "onBase", "quant", "empty")
    t = {x.name: x.dense_positions(4) for x in face.targets}
    # glTF metres become facer centimetres
    np.testing.assert_allclose(t["jawOpen"][2], np.array([0, 0.5, 0]) * CM)
    np.testing.assert_allclose(t["sparse"], np.array([[0, 0, 0], [0.25, 0, 0], [0, 0, 0],
                                                      [0, 0, -1]]) * CM)
    np.testing.assert_allclose(t["onBase"], np.array([[1, 1, 1]] + [[0.125] * 3] * 3) * CM)
    np.testing.assert_allclose(t["quant"], np.array([[16383 / 32767, 0, 0], [0, -1, 0],
                                                     [0, 0, 0], [0, 0, 1]]) * CM)
    empty = [x for x in face.targets if x.name == "empty"][0]
    assert len(empty) == 0
    np.testing.assert_array_equal(face.default_weights, [0, 0.5, 0, 0, 0])
    np.testing.assert_allclose(face.points, QUAD * CM)
    np.testing.assert_allclose(face.normals, np.zeros((4, 3)) + [0, 0, 1])  # interleaved (stride 24)
    np.testing.assert_array_equal(face.triangles, QUAD_TRI.reshape(-1, 3))


def test_node_transforms_instances_and_target_merging(tmp_path):
    doc = Doc()
    d = doc.acc(np.array([[0, 0, 1]] * 4, np.float32), "VEC3", bounds=True)
    head = quad_mesh(doc, [{"POSITION": d}], names=["jawOpen"], name="head")
    teeth = quad_mesh(doc, [{"POSITION": d}, {"POSITION": d}], name="teeth")   # unnamed
    eyes = quad_mesh(doc, [{"POSITION": d}], name="eyes")                       # unnamed
    parent = add_node(doc, head, translation=[0, 10, 0])
    # child: rotated 90 degrees about z, scaled 2, below the parent
    c = add_node(doc, teeth, root=False, rotation=[0, 0, np.sin(np.pi / 4), np.cos(np.pi / 4)],
                 scale=[2, 2, 2])
    doc.json["nodes"][parent]["children"] = [c]
    m = np.eye(4)
    m[:3, 3] = [5, 0, 0]
    add_node(doc, eyes, matrix=m.T.reshape(-1).tolist(), weights=[0.75])   # column-major
    face = read_gltf(write(tmp_path, doc))
    assert face.points.shape == (12, 3) and face.triangles.shape == (6, 3)
    np.testing.assert_allclose(face.points[:4], (QUAD + [0, 10, 0]) * CM)
    # (x, y) -> (-2y, 2x) then + (0, 10, 0)
    np.testing.assert_allclose(face.points[4:8], (np.column_stack(
        [-2 * QUAD[:, 1], 2 * QUAD[:, 0], QUAD[:, 2]]) + [0, 10, 0]) * CM, atol=1e-4)
    np.testing.assert_allclose(face.points[8:], (QUAD + [5, 0, 0]) * CM)
    assert face.target_names == ("jawOpen", "teeth_target0", "teeth_target1", "eyes_target0")
    np.testing.assert_array_equal(face.targets[0].indices, [0, 1, 2, 3])
    # target deltas are directions: rotated and scaled with the node, not translated
    np.testing.assert_allclose(face.targets[1].positions, np.array([[0, 0, 2]] * 4) * CM,
                               atol=1e-4)
    np.testing.assert_allclose(face.default_weights, [0, 0, 0, 0.75])
    np.testing.assert_array_equal(face.triangles[2], [4, 5, 6])


def test_targets_merged_by_name_across_meshes(tmp_path):
    doc = Doc()
    d = doc.acc(np.array([[0, -1, 0]] * 4, np.float32), "VEC3", bounds=True)
    a = quad_mesh(doc, [{"POSITION": d}], names=["jawOpen"])
    b = quad_mesh(doc, [{"POSITION": d}], names=["jawOpen"])
    add_node(doc, a)
    add_node(doc, b, translation=[3, 0, 0])
    face = read_gltf(write(tmp_path, doc))
    assert face.target_names == ("jawOpen",)
    np.testing.assert_array_equal(face.targets[0].indices, np.arange(8))


def test_single_unnamed_mesh_targets_numbered_and_normals_computed(tmp_path):
    doc = Doc()
    d = doc.acc(np.array([[0, 0, 1]] * 4, np.float32), "VEC3", bounds=True)
    add_node(doc, quad_mesh(doc, [{"POSITION": d}, {"POSITION": d}], normals=False))
    face = read_gltf(write(tmp_path, doc))
    assert face.target_names == ("target0", "target1")
    np.testing.assert_allclose(face.normals, np.tile([0, 0, 1.0], (4, 1)))


def sampler_doc(interp, times, output, n_targets=2):
    doc = Doc()
    d = doc.acc(np.array([[0, 0, 1]] * 4, np.float32), "VEC3", bounds=True)
    names = ["mouthSmileLeft", "jawOpen"][:n_targets]
    node = add_node(doc, quad_mesh(doc, [{"POSITION": d}] * n_targets, names=names))
    inp = doc.acc(np.asarray(times, np.float32).reshape(-1, 1), "SCALAR", bounds=True)
    out = doc.acc(np.asarray(output, np.float32).reshape(-1, 1), "SCALAR")
    doc.json["animations"] = [{"name": "talk", "samplers": [
        {"input": inp, "output": out, "interpolation": interp}],
        "channels": [{"sampler": 0, "target": {"node": node, "path": "weights"}},
                     {"sampler": 0, "target": {"node": node, "path": "scale"}}]}]
    return doc


def test_animation_step_linear_cubicspline(tmp_path):
    t = np.array([-0.5, 0.0, 0.25, 0.5, 1.0, 1.5])
    # LINEAR: values (2 keys x 2 targets)
    face = read_gltf(write(tmp_path, sampler_doc("LINEAR", [0, 1], [0, 1, 1, 0.5])))
    anim = face.animations[0]
    assert anim.name == "talk" and anim.interpolation == "LINEAR"
    assert any("scale of node" in s for s in face.skipped)
    np.testing.assert_allclose(anim.channels["mouthSmileLeft"].evaluate(t), [0, 0, .25, .5, 1, 1])
    np.testing.assert_allclose(anim.channels["jawOpen"].evaluate(t), [1, 1, .875, .75, .5, .5])
    # STEP
    face = read_gltf(write(tmp_path, sampler_doc("STEP", [0, 1], [0, 1, 1, 0.5]), "s.glb"))
    np.testing.assert_allclose(face.animations[0].channels["mouthSmileLeft"].evaluate(t),
                               [0, 0, 0, 0, 1, 1])
    # CUBICSPLINE: per key (in-tangents, values, out-tangents) x targets; one target
    # p(t) on [0, 1] with v0=0, b0=2 (out), v1=1, a1=0 (in): 2(t^3-2t^2+t) + (-2t^3+3t^2)
    out = [9, 0, 2,   0, 1, 9]
    face = read_gltf(write(tmp_path, sampler_doc("CUBICSPLINE", [0, 1], out, n_targets=1),
                           "c.glb"))
    ch = face.animations[0].channels["mouthSmileLeft"]
    u = np.array([0.25, 0.5, 0.75])
    np.testing.assert_allclose(ch.evaluate(u), 2 * (u**3 - 2 * u**2 + u) + (-2 * u**3 + 3 * u**2),
                               atol=1e-6)
    np.testing.assert_allclose(ch.evaluate([-1.0, 2.0]), [0, 1])  # glTF holds the ends


def test_keys_facer_cannot_play_are_a_located_format_error(tmp_path):
    # an out-tangent of 3.5e30 per second: beyond what a facer channel takes
    out = [0, 0, 2, 0, 1, 3.5e30]
    with pytest.raises(FormatError) as err:
        read_gltf(write(tmp_path, sampler_doc("CUBICSPLINE", [0, 1], out, n_targets=1)))
    message = str(err.value)
    assert "face.glb" in message and "animations[0].channels[0]" in message, message
    assert "target 'mouthSmileLeft'" in message and "slope of magnitude" in message, message


def test_gltf_json_with_data_uri_and_external_bin(tmp_path):
    doc = Doc()
    d = doc.acc(np.array([[0, 0, 1]] * 4, np.float32), "VEC3", bounds=True)
    add_node(doc, quad_mesh(doc, [{"POSITION": d}], names=["eyeBlink_L"]))
    (tmp_path / "a.gltf").write_text(doc.gltf_text())
    (tmp_path / "b.gltf").write_text(doc.gltf_text("b data.bin"))
    (tmp_path / "b data.bin").write_bytes(bytes(doc.blob))
    for name in ("a.gltf", "b.gltf"):
        face = load_gltf(tmp_path / name)
        assert face.morphs.names == ("eyeBlink_L",)
        # ARKit spelling recognised for the AU map, name kept as in the file
        assert face.au_map.gains("AU45L") == {"eyeBlink_L": 1.0}


# -- reading errors -------------------------------------------------------------------------
def good_doc():
    doc = Doc()
    d = doc.acc(np.array([[0, 0, 1]] * 4, np.float32), "VEC3", bounds=True)
    add_node(doc, quad_mesh(doc, [{"POSITION": d}], names=["a"]))
    return doc


@pytest.mark.parametrize("edit, fragment", [
    (lambda j: j["accessors"][0].update(count=40), "accessors[0]: expected 480 bytes in bufferViews[0]"),
    (lambda j: j["meshes"][0]["primitives"][0].update(indices=99), "accessor 99 out of range"),
    (lambda j: j["accessors"][0].update(componentType=5000), "componentType: expected one of"),
    (lambda j: j["asset"].update(version="1.0"), "asset.version: expected 2.x"),
    (lambda j: j["bufferViews"][0].update(byteLength=10**6), "lie outside buffer 0"),
    (lambda j: j["nodes"][0].update(weights=[0.1, 0.2]), "expected 1 weights (one per target), got 2"),
    (lambda j: j["scenes"][0].update(nodes=[7]), "node 7 out of range"),
])
def test_gltf_errors(tmp_path, edit, fragment):
    doc = good_doc()
    edit(doc.json)
    with pytest.raises(FormatError) as err:
        read_gltf(write(tmp_path, doc))
    assert fragment in str(err.value) and "face.glb" in str(err.value), str(err.value)


def test_gltf_index_out_of_range_and_target_count_mismatch(tmp_path):
    doc = good_doc()
    doc.json["meshes"][0]["primitives"][0]["indices"] = doc.acc(np.array([0, 1, 9], np.uint16),
                                                                "SCALAR", 5123)
    with pytest.raises(FormatError, match=r"indices: vertex index 9 out of range \(the primitive has 4"):
        read_gltf(write(tmp_path, doc))
    doc = good_doc()
    doc.json["meshes"][0]["primitives"][0]["targets"] = [
        {"POSITION": doc.acc(np.zeros((3, 3), np.float32), "VEC3")}]
    with pytest.raises(FormatError, match=r"targets\[0\]\.POSITION: expected 4 VEC3 deltas"):
        read_gltf(write(tmp_path, doc))


def test_gltf_truncated_and_garbage(tmp_path):
    data = good_doc().glb()
    for cut in (8, 30, len(data) - 5):
        (tmp_path / "t.glb").write_bytes(data[:cut])
        with pytest.raises(FormatError, match="truncated"):
            read_gltf(tmp_path / "t.glb")
    (tmp_path / "g.gltf").write_text("{ not json")
    with pytest.raises(FormatError, match=r"g\.gltf:1:3: expected glTF JSON"):
        read_gltf(tmp_path / "g.gltf")


def test_animation_output_count_checked(tmp_path):
    with pytest.raises(FormatError, match=r"output: expected 12 SCALAR weights \(2 keys x 2 "
                                          r"targets x 3"):
        read_gltf(write(tmp_path, sampler_doc("CUBICSPLINE", [0, 1], [0, 1, 1, 0.5])))
    with pytest.raises(FormatError, match="strictly increasing times"):
        read_gltf(write(tmp_path, sampler_doc("LINEAR", [1, 0], [0, 1, 1, 0.5]), "b.glb"))


# -- writing: the structure against the specification's rules ------------------------------
def parse_glb(path):
    data = path.read_bytes()
    magic, version, length = struct.unpack_from("<4sII", data)
    assert magic == b"glTF" and version == 2 and length == len(data)
    jlen, jtype = struct.unpack_from("<II", data, 12)
    assert jtype == 0x4E4F534A and jlen % 4 == 0
    doc = json.loads(data[20:20 + jlen])
    pos = 20 + jlen
    blen, btype = struct.unpack_from("<II", data, pos)
    assert btype == 0x004E4942 and blen % 4 == 0 and pos + 8 + blen == len(data)
    return doc, data[pos + 8:pos + 8 + blen]


SIZES = {5120: 1, 5121: 1, 5122: 2, 5123: 2, 5125: 4, 5126: 4}
NCOMP = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT4": 16}


def decode(doc, blob, i):
    a = doc["accessors"][i]
    dt = np.dtype(gltf.COMPONENT_TYPES[a["componentType"]]).newbyteorder("<")
    k = NCOMP[a["type"]]
    out = np.zeros((a["count"], k), dt)
    if "bufferView" in a:
        v = doc["bufferViews"][a["bufferView"]]
        start = v.get("byteOffset", 0) + a.get("byteOffset", 0)
        out = np.frombuffer(blob, dt, a["count"] * k, start).reshape(-1, k).copy()
    if "sparse" in a:
        s = a["sparse"]
        iv = doc["bufferViews"][s["indices"]["bufferView"]]
        idt = np.dtype(gltf.COMPONENT_TYPES[s["indices"]["componentType"]])
        idx = np.frombuffer(blob, idt, s["count"], iv.get("byteOffset", 0))
        assert (np.diff(idx.astype(np.int64)) > 0).all()   # strictly increasing (spec)
        vv = doc["bufferViews"][s["values"]["bufferView"]]
        out[idx] = np.frombuffer(blob, dt, s["count"] * k, vv.get("byteOffset", 0)).reshape(-1, k)
    return out


def check_spec(doc, blob):
    """The glTF 2.0 rules a validator checks on the parts facer writes."""
    assert doc["asset"]["version"] == "2.0"
    assert doc["buffers"][0]["byteLength"] <= len(blob) <= doc["buffers"][0]["byteLength"] + 3
    for v in doc["bufferViews"]:
        assert v["byteOffset"] % 4 == 0 and v["byteOffset"] + v["byteLength"] <= len(blob)
        assert "byteStride" not in v or (4 <= v["byteStride"] <= 252 and v["byteStride"] % 4 == 0)
    for a in doc["accessors"]:
        size = SIZES[a["componentType"]] * NCOMP[a["type"]]
        assert a["count"] >= 1
        if "bufferView" in a:
            v = doc["bufferViews"][a["bufferView"]]
            start = v["byteOffset"] + a.get("byteOffset", 0)
            assert start % SIZES[a["componentType"]] == 0
            assert a.get("byteOffset", 0) + size * a["count"] <= v["byteLength"]
        if "min" in a:
            vals = decode(doc, blob, doc["accessors"].index(a))
            assert len(a["min"]) == len(a["max"]) == NCOMP[a["type"]]
            np.testing.assert_allclose(a["min"], vals.min(0), rtol=0, atol=0)
            np.testing.assert_allclose(a["max"], vals.max(0), rtol=0, atol=0)
    mesh = doc["meshes"][0]
    n_targets = {len(p.get("targets", [])) for p in mesh["primitives"]}
    assert len(n_targets) == 1
    if n_targets != {0}:
        assert len(mesh["weights"]) == n_targets.pop() == len(mesh["extras"]["targetNames"])
    for p in mesh["primitives"]:
        pos = doc["accessors"][p["attributes"]["POSITION"]]
        assert "min" in pos and "max" in pos and pos["componentType"] == 5126
        for t in p.get("targets", []):
            assert set(t) <= set(p["attributes"])       # a target attribute needs its base
            ta = doc["accessors"][t["POSITION"]]
            assert "min" in ta and "max" in ta and ta["count"] == pos["count"]
        ia = doc["accessors"][p["indices"]]
        assert ia["componentType"] in (5121, 5123, 5125) and ia["type"] == "SCALAR"
        assert "byteStride" not in doc["bufferViews"][ia["bufferView"]]
        assert doc["bufferViews"][ia["bufferView"]]["target"] == 34963
        assert ia["count"] % 3 == 0 and decode(doc, blob, p["indices"]).max() < pos["count"]
    for anim in doc.get("animations", []):
        weights = {c["sampler"] for c in anim["channels"] if c["target"]["path"] == "weights"}
        for k, s in enumerate(anim["samplers"]):
            inp = doc["accessors"][s["input"]]
            assert inp["componentType"] == 5126 and inp["type"] == "SCALAR"
            assert "min" in inp and "max" in inp
            times = decode(doc, blob, s["input"])[:, 0]
            assert (np.diff(times) > 0).all()
            per = 3 if s["interpolation"] == "CUBICSPLINE" else 1
            out = doc["accessors"][s["output"]]
            if k in weights:
                assert out["count"] == inp["count"] * per * len(mesh["weights"])
            else:  # a joint rotation: one unit quaternion per key
                assert out["count"] == inp["count"] * per and out["type"] == "VEC4"
        for c in anim["channels"]:
            assert (c["target"]["path"], c["target"]["node"] == 0) in (("weights", True),
                                                                       ("rotation", False))


def small_face():
    from facer.testrig import test_rig

    return test_rig(8)


def test_export_follows_the_spec_and_round_trips(tmp_path):
    face = small_face()
    names = face.morphs.names
    curves = {
        names[0]: Channel([(0, 0, "flat", "flat"), (0.5, 1, "smooth", "smooth"),
                           (1.25, 0.2, "flat", "flat")]),
        names[1]: Channel([(0.3, 0, "linear", "linear"), (1.0, 1, 2.5, -1.0), (2.0, 0.5)],
                          extrapolate=("constant", "linear")),
    }
    path = tmp_path / "out.glb"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", GltfWarning)  # channels and skeleton are not written
        write_glb(path, face, [WeightsAnimation("talk", curves)])
    assert_valid(path)
    doc, blob = parse_glb(path)
    check_spec(doc, blob)
    assert doc["meshes"][0]["extras"]["targetNames"] == list(names)
    assert {p["material"] for p in doc["meshes"][0]["primitives"]} == {0, 1}
    back = read_gltf(path)
    assert back.target_names == names
    np.testing.assert_allclose(back.points, face.mesh.points, atol=1e-5)
    np.testing.assert_array_equal(back.triangles, face.mesh.triangles)
    assert {k: len(v) for k, v in back.parts.items()} == {k: len(v) for k, v in face.mesh.parts.items()}
    np.testing.assert_allclose(back.uv, face.mesh.uv, atol=1e-6)
    for a, b in zip(back.targets, face.morphs.targets):
        np.testing.assert_allclose(a.dense_positions(len(back.points)),
                                   b.dense_positions(len(back.points)), atol=1e-6)
    anim = back.animations[0]
    assert anim.name == "talk" and anim.interpolation == "CUBICSPLINE"
    t = np.linspace(-0.5, 2.0, 301)   # inside the animation's range, and beyond its start
    for name, ch in curves.items():
        np.testing.assert_allclose(anim.channels[name].evaluate(t), ch.evaluate(t), atol=2e-6)
    # an unanimated target holds its default weight
    np.testing.assert_allclose(anim.channels[names[2]].evaluate(t), 0.0)


def test_export_linear_and_step_when_exact(tmp_path):
    face = small_face()
    a, b = face.morphs.names[:2]
    lin = {a: Channel([(0, 0, "linear", "linear"), (1, 1, "linear", "linear")]),
           b: Channel([(0.5, 1, "linear", "linear"), (1, 0, "linear", "linear")])}
    step = {a: Channel([(0, 0, "step", "step"), (1, 1, "step", "step")])}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", GltfWarning)
        write_glb(tmp_path / "l.glb", face, {"lin": lin, "step": step})
    assert_valid(tmp_path / "l.glb")
    doc, blob = parse_glb(tmp_path / "l.glb")
    check_spec(doc, blob)
    kinds = [anim["samplers"][0]["interpolation"] for anim in doc["animations"]]
    assert kinds == ["LINEAR", "STEP"]
    back = {x.name: x for x in read_gltf(tmp_path / "l.glb").animations}
    t = np.linspace(-1, 2, 61)
    for name, ch in lin.items():
        np.testing.assert_allclose(back["lin"].channels[name].evaluate(t), ch.evaluate(t), atol=1e-6)
    np.testing.assert_allclose(back["step"].channels[a].evaluate(t), step[a].evaluate(t))


def test_export_inexact_curves_are_sampled_with_a_warning(tmp_path):
    face = small_face()
    a, b = face.morphs.names[:2]
    curves = {a: Channel([(0, 0, "step", "step"), (1, 1, "step", "step")]),
              b: Channel([(0, 0), (0.5, 1), (1, 0)])}
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        write_glb(tmp_path / "s.glb", face, {"mix": curves}, fps=30)
    assert_valid(tmp_path / "s.glb")
    assert any("sampled at 30 fps" in str(w.message) for w in caught)
    doc, blob = parse_glb(tmp_path / "s.glb")
    check_spec(doc, blob)
    back = read_gltf(tmp_path / "s.glb").animations[0]
    grid = np.arange(0, 1, 1 / 30)
    np.testing.assert_allclose(back.channels[b].evaluate(grid), curves[b].evaluate(grid), atol=1e-6)


def test_export_sparse_and_dense_targets_agree(tmp_path):
    face = small_face()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", GltfWarning)
        write_glb(tmp_path / "s.glb", face, sparse=True)
        write_glb(tmp_path / "d.glb", face, sparse=False)
    assert_valid(tmp_path / "s.glb", tmp_path / "d.glb")
    ds, bs = parse_glb(tmp_path / "s.glb")
    dd, bd = parse_glb(tmp_path / "d.glb")
    check_spec(ds, bs)
    check_spec(dd, bd)
    assert any("sparse" in a for a in ds["accessors"]) and not any("sparse" in a for a in dd["accessors"])
    assert len(bs) < len(bd)
    for x, y in zip(read_gltf(tmp_path / "s.glb").targets, read_gltf(tmp_path / "d.glb").targets):
        n = len(face.mesh.points)
        np.testing.assert_array_equal(x.dense_positions(n), y.dense_positions(n))


def test_export_refuses_unknown_targets_and_is_atomic(tmp_path):
    face = small_face()
    path = tmp_path / "x.glb"
    path.write_bytes(b"old")
    with pytest.raises(UnknownNameError, match="smile_l"):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", GltfWarning)
            write_glb(path, face, {"a": {"smile_l": Channel([(0, 1)])}})
    assert path.read_bytes() == b"old"
    assert [p.name for p in tmp_path.iterdir()] == ["x.glb"]


def test_loaded_character_evaluates_targets_and_default_weights(tmp_path):
    doc = Doc()
    d = doc.acc(np.array([[0, 0, 1]] * 4, np.float32), "VEC3", bounds=True)
    add_node(doc, quad_mesh(doc, [{"POSITION": d}], names=["mouthSmile_L"], weights=[0.5]))
    face = load_gltf(write(tmp_path, doc))
    assert face.dofs["mouthSmile_L"].default == 0.5
    np.testing.assert_allclose(face.evaluate().points[0], (QUAD + [0, 0, 0.5]) * CM)
    np.testing.assert_allclose(face.evaluate({"mouthSmile_L": 1}).points[0], (QUAD + [0, 0, 1]) * CM)
    assert face.au_map.gains("AU12L") == {"mouthSmile_L": 1.0}


@settings(max_examples=120, deadline=None)
@given(st.data())
def test_truncated_or_corrupted_glb_raises_format_error_only(tmp_path_factory, data):
    doc = sampler_doc("CUBICSPLINE", [0, 1], list(range(12)))
    raw = bytearray(doc.glb())
    if data.draw(st.booleans()):
        raw = raw[:data.draw(st.integers(0, len(raw)))]
    else:
        for _ in range(data.draw(st.integers(1, 4))):
            i = data.draw(st.integers(0, len(raw) - 1))
            raw[i] = data.draw(st.integers(0, 255))
    path = tmp_path_factory.mktemp("fuzz") / "f.glb"
    path.write_bytes(bytes(raw))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            read_gltf(path)
        except FormatError as err:
            assert "f.glb" in str(err)


def test_material_colour_only_when_the_file_gives_one(tmp_path):
    doc = good_doc()
    white = {"baseColorFactor": [1, 1, 1, 1]}
    doc.json["materials"] = [{"name": "Eye_L", "pbrMetallicRoughness": white},
                             {"name": "skinMat", "pbrMetallicRoughness":
                              {"baseColorFactor": [0.5, 0.25, 0.125, 1]}},
                             {"name": "teeth", "pbrMetallicRoughness": {}}]
    prim = doc.json["meshes"][0]["primitives"][0]
    prim["material"] = 0
    doc.json["meshes"][0]["primitives"] += [dict(prim, material=1), dict(prim, material=2)]
    face = read_gltf(write(tmp_path, doc))
    assert set(face.parts) == {"sclera", "skin", "teeth"}
    assert face.materials == {"skin": {"color": (0.5, 0.25, 0.125), "name": "skinMat"},
                              "sclera": {"name": "Eye_L"}, "teeth": {"name": "teeth"}}
    # the two primitives share their accessors, hence their vertices
    assert len(face.points) == 4 and len(face.triangles) == 6


def test_weights_animation_becomes_a_clip_and_a_clip_becomes_weights(tmp_path):
    from facer.clip import Clip

    path = write(tmp_path, sampler_doc("LINEAR", [0, 1], [0, 1, 1, 0.5]))
    face = load_gltf(path)
    anim = read_gltf(path).animations[0]
    clip = anim.to_clip(fps=24)
    assert clip.fps == 24 and clip.range == (0.0, 1.0) and clip.name == "talk"
    t = np.linspace(0, 1, 9)
    pose = clip.evaluate(t, face)
    np.testing.assert_allclose(pose["mouthSmileLeft"], t)
    np.testing.assert_allclose(pose["jawOpen"], 1 - 0.5 * t)
    # and back: a clip on AU channels, sampled through the rig and the AU map
    au_clip = Clip({"AU26": Channel([(0, 0), (0.5, 1)], name="AU26")}, fps=4, name="open")
    weights = gltf.clip_weights(face, au_clip)
    assert weights.name == "open"
    np.testing.assert_allclose(weights.channels["jawOpen"].times, [0, 0.25, 0.5])
    np.testing.assert_allclose(weights.channels["jawOpen"].values,
                               au_clip["AU26"].evaluate([0, 0.25, 0.5]))
    np.testing.assert_allclose(weights.channels["mouthSmileLeft"].values, 0)
    write_glb(tmp_path / "open.glb", face, [au_clip])
    assert_valid(tmp_path / "open.glb")
    back = read_gltf(tmp_path / "open.glb").animations[0]
    assert back.name == "open" and back.interpolation == "LINEAR"
    np.testing.assert_allclose(back.channels["jawOpen"].evaluate([0.125, 0.375]),
                               weights.channels["jawOpen"].evaluate([0.125, 0.375]), atol=1e-6)


@pytest.mark.parametrize("bad, fragment", [
    ("NORMAL", "attributes.NORMAL: expected 4 VEC3 values like POSITION, got 3 x 3"),
    ("TEXCOORD_0", "attributes.TEXCOORD_0: expected 4 VEC2 values like POSITION, got 4 x 3"),
    ("target POSITION",
     "targets[0].POSITION: expected 4 VEC3 deltas like the primitive's POSITION, got 3 x 3"),
    ("target NORMAL",
     "targets[0].NORMAL: expected 4 VEC3 deltas like the primitive's NORMAL, got 4 x 2"),
])
def test_vertex_arrays_must_match_position(tmp_path, bad, fragment):
    doc = Doc()
    three = doc.acc(np.zeros((3, 3), np.float32), "VEC3")
    targets = {"target POSITION": [{"POSITION": three}],
               "target NORMAL": [{"NORMAL": doc.acc(np.zeros((4, 2), np.float32), "VEC2")}]}
    mesh = quad_mesh(doc, targets.get(bad, []), names=["a"] if bad in targets else None)
    attrs = doc.json["meshes"][mesh]["primitives"][0]["attributes"]
    if bad == "NORMAL":
        attrs["NORMAL"] = three
    elif bad == "TEXCOORD_0":
        attrs["TEXCOORD_0"] = doc.acc(np.zeros((4, 3), np.float32), "VEC3")
    add_node(doc, mesh)
    with pytest.raises(FormatError) as info:
        read_gltf(write(tmp_path, doc))
    assert fragment in str(info.value)
