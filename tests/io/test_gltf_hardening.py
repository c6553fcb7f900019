"""Bad glTF files end in a located FormatError: the JSON guard (nesting depth, integer length,
non-finite constants), vectors of the wrong length, and a mutation fuzz of a facer export's
JSON in which every mutant either loads or raises FormatError naming the file."""

from __future__ import annotations

import json
import random
import warnings

import pytest
from test_gltf import good_doc, write

from facer.errors import FormatError
from facer.io.gltf import load_gltf, read_gltf, write_glb
from facer.io.gltf.container import MAX_DEPTH, MAX_INT_DIGITS


def gltf_file(tmp_path, doc_json, name="bad.gltf"):
    path = tmp_path / name
    path.write_text(doc_json if isinstance(doc_json, str) else json.dumps(doc_json))
    return path


@pytest.mark.parametrize("text, fragment", [
    ("[" * 100_000 + "]" * 100_000, f"nested at most {MAX_DEPTH} deep"),
    ('{"asset": {"version": "2.0"}, "x": ' + "[" * 70 + "]" * 70 + "}", "nested at most"),
    ('{"asset": {"version": "2.0"}, "scene": ' + "9" * 5000 + "}",
     f"at most {MAX_INT_DIGITS} digits, got one of 5000"),
    ('{"asset": {"version": "2.0"}, "scene": NaN}', "expected a finite number, got NaN"),
    ('{"asset": {"version": "2.0"}, "scene": -Infinity}', "got -Infinity"),
])
def test_json_guard(tmp_path, text, fragment):
    with pytest.raises(FormatError) as err:
        read_gltf(gltf_file(tmp_path, text))
    assert fragment in str(err.value) and "bad.gltf" in str(err.value), str(err.value)


def test_json_guard_ignores_brackets_and_digits_inside_strings(tmp_path):
    doc = good_doc()
    doc.json["asset"]["generator"] = "[" * 200 + "1" * 100
    face = read_gltf(write(tmp_path, doc))
    assert face.target_names == ("a",)


@pytest.mark.parametrize("field, value, fragment", [
    ("scale", [1, 2], "nodes[0].scale: expected 3 numbers, got 2"),
    ("translation", [0, 1], "nodes[0].translation: expected 3 numbers, got 2"),
    ("translation", [0, 1, 2, 3], "nodes[0].translation: expected 3 numbers, got 4"),
    ("rotation", [0, 0, 1], "nodes[0].rotation: expected 4 numbers, got 3"),
    ("matrix", [1] * 15, "nodes[0].matrix: expected 16 numbers, got 15"),
    ("scale", "big", "nodes[0].scale: expected 3 numbers, got \"big\""),
    ("rotation", [0, 0, 0, 0], "nodes[0].rotation: expected a unit quaternion"),
])
def test_node_vectors_of_the_wrong_length(tmp_path, field, value, fragment):
    doc = good_doc()
    doc.json["nodes"][0][field] = value
    with pytest.raises(FormatError) as err:
        read_gltf(write(tmp_path, doc))
    assert fragment in str(err.value) and "face.glb" in str(err.value), str(err.value)


def test_broken_facer_extras_are_located(tmp_path):
    from facer.testrig import test_rig

    path = tmp_path / "rig.gltf"
    write_glb(path, test_rig(8))
    doc = json.loads(path.read_text())
    del doc["extras"]["facer"]["rig"]
    path.write_text(json.dumps(doc))
    with pytest.raises(FormatError, match=r"rig\.gltf: extras\.facer: expected a 'rig' field"):
        load_gltf(path)
    doc["extras"]["facer"]["rig"] = {"dofs": {"a": {"default": 0.5}}}   # not this face's rig
    path.write_text(json.dumps(doc))
    with pytest.raises(FormatError, match=r"rig\.gltf: extras\.facer: "):
        load_gltf(path)


@pytest.mark.parametrize("values, fragment", [
    ({"age": 300}, "identity 'x': age: expected a value in 18..85, got 300"),
    ({"agee": 40}, "unknown identity parameter 'agee'"),
    ({"melanin": "dark"}, "melanin: expected a number"),
    ([["age", 40]], 'expected {"name": ..., "values": {parameter: number}}, got list values'),
])
def test_a_broken_identity_block_is_located(tmp_path, values, fragment):
    """Who the face is (``extras.facer.identity``) is checked as an identity file is: an
    unknown parameter named beside the known ones, a value outside its range refused."""
    from facer.testrig import test_rig

    path = tmp_path / "who.gltf"
    write_glb(path, test_rig(8))
    doc = json.loads(path.read_text())
    doc["extras"]["facer"]["identity"] = {"name": "x", "values": values}
    path.write_text(json.dumps(doc))
    with pytest.raises(FormatError) as err:
        load_gltf(path)
    assert "who.gltf: extras.facer.identity: " in str(err.value) and fragment in str(err.value), \
        str(err.value)


JUNK = [-1, 0, 2**40, 1e300, -1e-300, 0.5, "x", "", None, True, [], {}, [0], [1, 2],
        {"a": 1}, [[[]]], "data:,", 3]


def _mutate(rng, node):
    """A random path into ``node`` (dicts and lists) with its value replaced by junk."""
    parent, key = None, None
    cur = node
    for _ in range(rng.randint(1, 8)):
        if isinstance(cur, dict) and cur:
            parent, key = cur, rng.choice(list(cur))
        elif isinstance(cur, list) and cur:
            parent, key = cur, rng.randrange(len(cur))
        else:
            break
        cur = parent[key]
    if parent is not None:
        parent[key] = json.loads(json.dumps(rng.choice(JUNK)))  # a fresh copy


def test_mutated_exports_load_or_raise_format_errors(tmp_path):
    from facer.testrig import test_rig

    src = tmp_path / "rig.gltf"
    from facer.clip import Clip, ClipChannel
    from facer.channel import Channel

    rig = test_rig(6)
    jaw = [d for d in rig.dofs.names if d.startswith("jaw.")][0]
    clip = Clip([ClipChannel(jaw, Channel([(0, 0), (1, 0.3)]), "t")], fps=5, range=(0, 1),
                name="open")
    write_glb(src, rig, [clip])
    base = json.loads(src.read_text())
    rng = random.Random(11)
    outcomes = {"loaded": 0, "FormatError": 0}
    for k in range(300):
        doc = json.loads(json.dumps(base))
        for _ in range(rng.randint(1, 3)):
            _mutate(rng, doc)
        path = tmp_path / "rig.gltf"
        path.write_text(json.dumps(doc))
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            try:
                load_gltf(path)
                outcomes["loaded"] += 1
            except FormatError as err:
                assert "rig.gltf" in str(err), (k, str(err))
                outcomes["FormatError"] += 1
    assert outcomes["FormatError"] > 100, outcomes
