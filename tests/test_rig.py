"""The rig: groups, expressions in dependency order, clamping, the binding split, TOML files."""

from __future__ import annotations

import math
import textwrap

import numpy as np
import pytest
import tomli_w
from hypothesis import given, settings
from hypothesis import strategies as st

from facer.dof import DOF, DOFSet, Pose
from facer.errors import (
    CycleError,
    DuplicateNameError,
    ExpressionError,
    FormatError,
    NonFiniteError,
    UnknownNameError,
)
from facer.rig import Group, Rig, parse_axis


def face_dofs() -> DOFSet:
    return DOFSet([
        DOF.morph("smile"),
        DOF.morph("surprise"),
        DOF.morph("jaw_open"),
        DOF("cheek", 0.0, -1.0, 1.0),
        DOF.joint("jaw.rx"),
        DOF.morph("brow_up"),
    ])


def face_rig(**kw) -> Rig:
    return Rig(
        face_dofs(),
        groups=[Group("smile", {"cheek": 0.5}), Group("surprise", {"brow_up": 0.8})],
        expressions=["jaw.rx = jaw_open * 0.3", "jaw_open = 0.5*smile + clamp(surprise, 0, 1)"],
        morph_bindings={"smile": "Smile", "jaw_open": "JawOpen", "brow_up": "BrowUp"},
        joint_bindings={"jaw.rx": ("jaw", "x")},
        **kw,
    )


# ---------------------------------------------------------------------------------------------
# resolve: hand-computed values


def test_resolve_hand_computed():
    rig = face_rig()
    assert rig.order.index("jaw_open") < rig.order.index("jaw.rx")
    x = rig.dofs.values({"smile": [0.0, 0.5, 1.0], "surprise": [0.2, 0.4, 2.0],
                         "brow_up": [0.0, 0.1, 0.5]})
    r = rig.resolve(x)
    # frame 1: jaw_open = 0.25 + 0.4; jaw.rx = 0.65*0.3; cheek = 0.5*0.5; brow = 0.1 + 0.8*0.4
    np.testing.assert_allclose(r[1], [0.5, 0.4, 0.65, 0.25, 0.195, 0.42])
    # frame 2: surprise 2 is clamped to 1 before use; jaw_open 1.5 clamps to 1 and jaw.rx
    # reads the clamped value; brow 0.5 + 0.8 clamps to 1
    np.testing.assert_allclose(r[2], [1.0, 1.0, 1.0, 0.5, 0.3, 1.0])
    np.testing.assert_allclose(r[0], [0.0, 0.2, 0.2, 0.0, 0.06, 0.16])
    assert r.shape == (3, 6) and r.dtype == np.float64 and r.flags.c_contiguous


def test_resolve_does_not_modify_its_input():
    rig = face_rig()
    x = rig.dofs.values({"smile": [0.5, 2.0]})
    before = x.copy()
    rig.resolve(x)
    np.testing.assert_array_equal(x, before)


def test_resolve_accepts_pose_mapping_and_one_frame():
    rig = face_rig()
    x = rig.dofs.values({"smile": 0.5, "surprise": 0.25})
    want = rig.resolve(x)
    pose = Pose(("surprise", "smile"), np.array([[0.25, 0.5]]))
    np.testing.assert_array_equal(rig.resolve(pose), want)
    np.testing.assert_array_equal(rig.resolve({"smile": 0.5, "surprise": 0.25}), want)
    np.testing.assert_array_equal(rig.resolve(x[0]), want)
    np.testing.assert_array_equal(rig(x), want)


def test_seed_statement_on_a_rig_matches_numpy():
    dofs = DOFSet([DOF(f"d{i}", 0.0, -100, 100) for i in range(30)])
    rig = Rig(dofs, expressions=["DOF[27] = DOF[3]*6.0 - sin(DOF[2]) + DOF[14]"])
    x = np.random.default_rng(3).uniform(-1, 1, size=(100, 30))
    r = rig.resolve(x)
    np.testing.assert_allclose(r[:, 27], x[:, 3] * 6.0 - np.sin(x[:, 2]) + x[:, 14], atol=1e-15)
    np.testing.assert_array_equal(np.delete(r, 27, axis=1), np.delete(x, 27, axis=1))


def test_groups_add_gain_times_the_resolved_master():
    dofs = DOFSet([DOF("m1"), DOF("m2"), DOF("s", 0.0, -10, 10), DOF("t")])
    rig = Rig(dofs, [Group("m1", {"s": 2.0, "t": -1.0}), Group("m2", {"s": 0.5})],
              ["m1 = m2 * 3"])
    r = rig.resolve(np.array([[9.0, 1.0, 0.25, 1.0]]))
    # m1 = 3 (expression); s = 0.25 + 2*3 + 0.5*1; t = 1 - 3
    np.testing.assert_allclose(r, [[3.0, 1.0, 6.75, -2.0]])
    # a group sum is clamped to the slave's range
    assert rig.resolve(np.array([[0, 4.0, 0, 0]]))[0, 2] == 10.0


def test_expression_target_that_is_also_a_slave():
    dofs = DOFSet([DOF("a"), DOF("b"), DOF("c")])
    rig = Rig(dofs, [Group("a", {"c": 10.0})], {"c": "b * 2"})
    # the expression replaces c's input, then the group adds: c = 2b + 10a
    np.testing.assert_allclose(rig.resolve(np.array([[1.0, 3.0, 100.0]])), [[1.0, 3.0, 16.0]])


def test_expressions_may_come_in_any_order():
    dofs = DOFSet([DOF(n) for n in "abcd"])
    stmts = ["d = c + 1", "c = b * 2", "b = a - 1"]
    r1 = Rig(dofs, expressions=stmts).resolve(np.array([[5.0, 0, 0, 0]]))
    r2 = Rig(dofs, expressions=stmts[::-1]).resolve(np.array([[5.0, 0, 0, 0]]))
    np.testing.assert_array_equal(r1, [[5.0, 4.0, 8.0, 9.0]])
    np.testing.assert_array_equal(r1, r2)
    assert Rig(dofs, expressions=stmts).order == ("b", "c", "d")


def test_mapping_and_index_forms_of_expressions():
    dofs = DOFSet([DOF(n) for n in "abc"])
    x = np.array([[1.0, 2.0, 0.0]])
    want = Rig(dofs, expressions=["c = a + b"]).resolve(x)
    np.testing.assert_array_equal(Rig(dofs, expressions={"c": "a + b"}).resolve(x), want)
    np.testing.assert_array_equal(Rig(dofs, expressions={"DOF[2]": "DOF[0] + DOF[1]"}).resolve(x),
                                  want)
    np.testing.assert_array_equal(Rig(dofs, expressions="DOF[2] = a + DOF[1]").resolve(x), want)


# ---------------------------------------------------------------------------------------------
# refusals


@pytest.mark.parametrize("groups, expressions, members", [
    ((), ["a = b", "b = a"], {"a", "b"}),
    ((), ["a = a + 1"], {"a"}),
    ([Group("a", {"a": 1.0})], (), {"a"}),
    ([Group("a", {"b": 1.0})], ["c = b", "a = c * 2"], {"a", "b", "c"}),
    ([Group("c", {"d": 1.0})], ["a = b", "b = d", "d = a + c"], {"a", "b", "d"}),
])
def test_cycles_are_named(groups, expressions, members):
    dofs = DOFSet([DOF(n) for n in "abcd"])
    with pytest.raises(CycleError) as info:
        Rig(dofs, groups, expressions)
    assert set(info.value.cycle) == members
    assert "form a cycle" in str(info.value)
    for name in members:
        assert name in str(info.value)


def test_cycle_is_listed_in_reading_order():
    dofs = DOFSet([DOF(n) for n in "abc"])
    with pytest.raises(CycleError) as info:
        Rig(dofs, expressions=["a = b", "b = c", "c = a"])
    cyc = info.value.cycle
    i = cyc.index("a")
    assert cyc[i:] + cyc[:i] == ["a", "b", "c"]  # a reads b, b reads c, c reads a


def test_two_expressions_for_one_dof():
    with pytest.raises(DuplicateNameError, match="'b' is the target of two expressions: "
                       "'b = a' and 'DOF\\[1\\] = 2\\*a'"):
        Rig(DOFSet([DOF("a"), DOF("b")]), expressions=["b = a", "DOF[1] = 2*a"])
    with pytest.raises(DuplicateNameError, match="'b = a' and 'DOF\\[1\\] = 2\\*a'"):
        Rig(DOFSet([DOF("a"), DOF("b")]), expressions={"b": "a", "DOF[1]": "2*a"})


def test_unknown_names_list_the_known():
    dofs = DOFSet([DOF("smile"), DOF("jaw_open")])
    with pytest.raises(ExpressionError, match="unknown DOF 'smiel'.*known: smile, jaw_open") as i:
        Rig(dofs, expressions=["jaw_open = 2 * smiel"])
    assert i.value.column == 16
    with pytest.raises(UnknownNameError, match="'jaw_opn'.*did you mean jaw_open"):
        Rig(dofs, expressions={"jaw_opn": "smile"})
    with pytest.raises(ExpressionError, match="unknown target DOF 'jaw_opn'.*known") as i:
        Rig(dofs, expressions=["smile = 1", " jaw_opn = smile"])
    assert i.value.column == 2
    with pytest.raises(UnknownNameError, match="master.*'frown'"):
        Rig(dofs, [Group("frown", {"smile": 1.0})])
    with pytest.raises(UnknownNameError, match="slaves.*'jaw'"):
        Rig(dofs, [Group("smile", {"jaw": 1.0})])
    with pytest.raises(UnknownNameError, match="morph bindings.*'smle'"):
        Rig(dofs, morph_bindings={"smle": "Smile"})
    with pytest.raises(UnknownNameError, match="joint bindings.*'jaw'"):
        Rig(dofs, joint_bindings={"jaw": ("jaw", 0)})
    with pytest.raises(ExpressionError, match="out of range"):
        Rig(dofs, expressions=["DOF[5] = smile"])


def test_bad_groups_and_bindings():
    with pytest.raises(NonFiniteError):
        Group("a", {"b": math.nan})
    with pytest.raises(TypeError, match="must be a number"):
        Group("a", {"b": "1"})
    dofs = DOFSet([DOF("a"), DOF("b"), DOF("c")])
    with pytest.raises(DuplicateNameError, match="'T' is bound to both 'a' and 'b'"):
        Rig(dofs, morph_bindings={"a": "T", "b": "T"})
    with pytest.raises(DuplicateNameError, match="joint 'j' axis y is bound to both"):
        Rig(dofs, joint_bindings={"a": ("j", 1), "b": ("j", "ry")})
    with pytest.raises(ValueError, match="expected an axis"):
        Rig(dofs, joint_bindings={"a": ("j", 6)})
    assert [parse_axis(a) for a in (0, 1, 2, "x", "Y", "rz")] == [0, 1, 2, 0, 1, 2]
    assert [parse_axis(a) for a in (3, "tx", "TY", "tz")] == [3, 3, 4, 5]


def test_non_finite_values_are_rejected_naming_the_dof():
    rig = face_rig()
    x = rig.dofs.values({"surprise": [0.0, math.nan]})
    with pytest.raises(NonFiniteError, match="DOF 'surprise'.*frame 1"):
        rig.resolve(x)
    dofs = DOFSet([DOF("x", 0, -2, 2), DOF("y")])
    rig = Rig(dofs, expressions=["y = log(x)"])
    with pytest.raises(NonFiniteError) as info:
        rig.resolve(np.array([[1.0, 0.0], [2.0, 0.0], [-1.0, 0.0]]))
    msg = str(info.value)
    assert "DOF 'y'" in msg and "'y = log(x)'" in msg and "frame 2" in msg and "x=-1" in msg
    # a guarded expression is fine
    rig = Rig(dofs, expressions=["y = log(x) if x > 0 else 0"])
    np.testing.assert_allclose(rig.resolve(np.array([[-1.0, 0.0]])), [[-1.0, 0.0]])


# ---------------------------------------------------------------------------------------------
# vectorisation: equal to a straightforward per-frame resolution


def reference_resolve(rig: Rig, x: np.ndarray) -> np.ndarray:
    """One frame at a time, one DOF at a time, by memoised recursion over the dependencies."""
    names = rig.names
    lo, hi = rig.dofs.mins, rig.dofs.maxs
    exprs = {s.target_name(rig.dofs): s.expression for s in rig.expressions}
    masters: dict[str, list[tuple[str, float]]] = {}
    for g in rig.groups:
        for s, gain in g.slaves.items():
            masters.setdefault(s, []).append((g.master, gain))
    out = np.empty_like(x)
    for t, row in enumerate(x):
        row = np.clip(row, lo, hi)
        done: dict[str, float] = {}

        def value(name: str) -> float:
            if name in done:
                return done[name]
            j = names.index(name)
            if name in exprs:
                e = exprs[name]
                for d in e.dependency_names(names):
                    value(d)
                vec = np.array([done.get(n, row[k]) for k, n in enumerate(names)])
                v = e.compile(names)(vec)
            else:
                v = row[j]
            for m, gain in masters.get(name, []):
                v += gain * value(m)
            done[name] = float(np.clip(v, lo[j], hi[j]))
            return done[name]

        out[t] = [value(n) for n in names]
    return out


def test_vectorised_equals_per_frame():
    rig = face_rig()
    x = np.random.default_rng(4).uniform(-0.5, 1.5, size=(64, len(rig.dofs)))
    batch = rig.resolve(x)
    np.testing.assert_allclose(batch, reference_resolve(rig, x), rtol=0, atol=1e-14)
    frames = np.vstack([rig.resolve(row) for row in x])
    np.testing.assert_array_equal(batch, frames)


@st.composite
def random_rigs(draw):
    """Random acyclic rigs: DOF i may only read DOFs of lower index (then shuffled)."""
    k = draw(st.integers(2, 8))
    names = [f"q{i}" for i in range(k)]
    bounds = draw(st.lists(st.tuples(st.floats(-3, 0), st.floats(0, 3)), min_size=k, max_size=k))
    dofs = [DOF(n, 0.0, lo, hi) for n, (lo, hi) in zip(names, bounds)]
    groups, exprs = [], []
    gain = st.floats(-2, 2, allow_nan=False)
    for i in range(1, k):
        if draw(st.booleans()):
            m = draw(st.integers(0, i - 1))
            groups.append(Group(names[m], {names[i]: draw(gain)}))
        if draw(st.booleans()):
            a, b = draw(st.integers(0, i - 1)), draw(st.integers(0, i - 1))
            op = draw(st.sampled_from(["+", "-", "*"]))
            fn = draw(st.sampled_from(["", "sin", "abs", "cos"]))
            exprs.append(f"{names[i]} = {fn}({names[a]} {op} {draw(gain)!r}*{names[b]})")
    perm = draw(st.permutations(range(k)))
    return Rig(DOFSet([dofs[p] for p in perm]), groups, draw(st.permutations(exprs)))


@settings(max_examples=60, deadline=None)
@given(random_rigs(), st.integers(0, 2 ** 32 - 1))
def test_random_rigs_vectorised_equals_reference(rig, seed):
    x = np.random.default_rng(seed).uniform(-4, 4, size=(9, len(rig.dofs)))
    np.testing.assert_allclose(rig.resolve(x), reference_resolve(rig, x), rtol=1e-12, atol=1e-12)


@settings(max_examples=50, deadline=None)
@given(st.lists(st.floats(-2, 2), min_size=3, max_size=3), st.integers(0, 2 ** 32 - 1))
def test_gain_zero_leaves_slaves_unchanged(values, seed):
    dofs = DOFSet([DOF("m", 0, -5, 5), DOF("s1", 0, -5, 5), DOF("s2", 0, -5, 5)])
    rig = Rig(dofs, [Group("m", {"s1": 0.0, "s2": 0.0})])
    x = np.random.default_rng(seed).uniform(-5, 5, size=(6, 3))
    x[0] = values
    np.testing.assert_array_equal(rig.resolve(x), x)


@settings(max_examples=50, deadline=None)
@given(st.floats(-3, 3), st.floats(-3, 3), st.floats(-3, 3))
def test_unbounded_groups_are_linear_in_the_master(g1, g2, k):
    dofs = DOFSet([DOF("m"), DOF("s1"), DOF("s2")])
    rig = Rig(dofs, [Group("m", {"s1": g1}), Group("m", {"s2": g2})])
    x = np.array([[1.0, 0.0, 0.0], [k, 0.0, 0.0]])
    r = rig.resolve(x)
    np.testing.assert_allclose(r[1, 1:], k * r[0, 1:], atol=1e-12)
    np.testing.assert_allclose(r[0, 1:], [g1, g2])


# ---------------------------------------------------------------------------------------------
# the split by binding


def test_morph_weights_follow_the_target_order():
    rig = face_rig()
    r = rig.resolve(rig.dofs.values({"smile": [0.2, 0.6], "brow_up": [0.0, 0.3]}))
    names = ["BrowUp", "Blink_L", "Smile", "JawOpen"]
    w = rig.morph_weights(r, names)
    assert w.shape == (2, 4)
    np.testing.assert_array_equal(w[:, 0], r[:, rig.dofs.index("brow_up")])
    np.testing.assert_array_equal(w[:, 1], 0.0)  # not bound: weight 0
    np.testing.assert_array_equal(w[:, 2], r[:, rig.dofs.index("smile")])
    np.testing.assert_array_equal(w[:, 3], r[:, rig.dofs.index("jaw_open")])
    # another order, then the first again (cached index arrays stay right)
    w2 = rig.morph_weights(r, names[::-1])
    np.testing.assert_array_equal(w2, w[:, ::-1])
    np.testing.assert_array_equal(rig.morph_weights(r, names), w)
    np.testing.assert_array_equal(rig.morph_weights(r[0], names), w[:1])
    with pytest.raises(UnknownNameError, match="unknown morph target 'JawOpen'"):
        rig.morph_weights(r, ["Smile", "BrowUp"])


def test_joint_angles():
    rig = face_rig()
    r = rig.resolve(rig.dofs.values({"smile": [0.0, 1.0]}))
    joints = ["head", "jaw", "eye_L"]
    base = np.array([[0.1, 0.2, 0.3], [0.4, 0.5, 0.6], [0.7, 0.8, 0.9]])
    a = rig.joint_angles(r, joints, base)
    assert a.shape == (2, 3, 3)
    np.testing.assert_array_equal(a[:, 0], np.broadcast_to(base[0], (2, 3)))
    np.testing.assert_array_equal(a[:, 1, 0], r[:, rig.dofs.index("jaw.rx")])
    np.testing.assert_array_equal(a[:, 1, 1:], np.broadcast_to(base[1, 1:], (2, 2)))
    z = rig.joint_angles(r, joints)
    np.testing.assert_array_equal(z[:, 1, 0], a[:, 1, 0])
    assert np.count_nonzero(z[:, [0, 2]]) == 0
    with pytest.raises(UnknownNameError, match="unknown joint 'jaw'"):
        rig.joint_angles(r, ["head"])
    with pytest.raises(ValueError, match=r"expected shape \(3, 3\)"):
        rig.joint_angles(r, joints, base[:2])
    with pytest.raises(ValueError, match=r"resolved DOF values"):
        rig.joint_angles(r[:, :3], joints)


# ---------------------------------------------------------------------------------------------
# rigs as DOF mappings


def test_bind_a_subset_rig_to_characters():
    rig_dofs = DOFSet([DOF("a", 0, -1, 1), DOF("b", 0, -1, 1), DOF("c", 0, -10, 10)])
    rig = Rig(rig_dofs, [Group("a", {"c": 2.0})], ["DOF[2] = DOF[0] + 3*b"],
              morph_bindings={"c": "C"})
    # a character with more DOFs, in another order, with its own ranges
    char1 = DOFSet([DOF("x"), DOF("c", 0, -100, 100), DOF("b"), DOF("a"), DOF("y")])
    char2 = DOFSet([DOF("b"), DOF("a"), DOF("c", 0, -1, 1)])
    b1, b2 = rig.bind(char1), rig.bind(char2)
    assert b1.names == char1.names
    x1 = char1.values({"a": 0.5, "b": 2.0, "x": 7.0, "y": -7.0})
    r1 = b1.resolve(x1)
    # c = a + 3b + 2a, with char1's ranges (b = 2 is in range there)
    np.testing.assert_allclose(r1, [[7.0, 7.5, 2.0, 0.5, -7.0]])
    r2 = b2.resolve(char2.values({"a": 0.5, "b": 2.0}))
    np.testing.assert_allclose(r2, [[2.0, 0.5, 1.0]])  # c clamped by char2's range
    np.testing.assert_allclose(b1.morph_weights(r1, ["C"]), [[7.5]])
    # the rig on its own DOFs clamps b to [-1, 1]
    np.testing.assert_allclose(rig.resolve(rig_dofs.values({"a": 0.5, "b": 2.0})),
                               [[0.5, 1.0, 4.5]])


def test_bind_names_missing_dofs():
    rig = Rig(DOFSet([DOF("smile"), DOF("jaw_open")]), expressions=["jaw_open = smile"])
    with pytest.raises(UnknownNameError, match="'jaw_open'.*known: smile, brow"):
        rig.bind(DOFSet([DOF("smile"), DOF("brow")]))


# ---------------------------------------------------------------------------------------------
# TOML


RIG_TOML = textwrap.dedent('''\
    # a small face rig
    expressions = [
        "jaw_open = 0.5*smile + clamp(surprise, 0, 1)",
        "DOF[4] = DOF[2] * 0.3",
    ]

    [dofs.smile]
    kind = "morph"
    min = 0.0
    max = 1.0

    [dofs.surprise]
    kind = "morph"
    min = 0.0
    max = 1.0

    [dofs.jaw_open]
    kind = "morph"
    min = 0
    max = 1

    [dofs.cheek]
    min = -1.0
    max = 1.0

    [dofs."jaw.rx"]
    kind = "joint"
    min = -0.5
    max = 0.5

    [groups.smile]
    cheek = 0.5

    [morphs]
    smile = "Smile"
    jaw_open = "JawOpen"

    [joints]
    "jaw.rx" = "jaw.x"
''')


def test_from_toml(tmp_path):
    path = tmp_path / "face.rig.toml"
    path.write_text(RIG_TOML)
    rig = Rig.from_toml(path)
    assert rig.names == ("smile", "surprise", "jaw_open", "cheek", "jaw.rx")
    assert rig.dofs["jaw.rx"].kind == "joint" and rig.dofs["cheek"].min == -1.0
    assert rig.joint_bindings == {"jaw.rx": ("jaw", 0)}
    r = rig.resolve({"smile": 0.5, "surprise": 0.4})
    np.testing.assert_allclose(r, [[0.5, 0.4, 0.65, 0.25, 0.195]])


def test_dict_round_trip_through_toml(tmp_path):
    path = tmp_path / "a.toml"
    path.write_text(RIG_TOML)
    rig = Rig.from_toml(path)
    again = tmp_path / "b.toml"
    again.write_text(tomli_w.dumps(rig.to_dict()))
    rig2 = Rig.from_toml(again)
    assert rig2.dofs == rig.dofs and rig2.groups == rig.groups
    assert rig2.morph_bindings == rig.morph_bindings and rig2.joint_bindings == rig.joint_bindings
    x = np.random.default_rng(5).uniform(-1, 1, size=(10, 5))
    np.testing.assert_array_equal(rig2.resolve(x), rig.resolve(x))


def test_expressions_as_a_table():
    rig = Rig.from_dict({"dofs": {"a": {}, "b": {}}, "expressions": {"b": "a * 2"}})
    np.testing.assert_array_equal(rig.resolve({"a": 1.5}), [[1.5, 3.0]])


def _write(tmp_path, text):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    return path


def test_toml_syntax_error_is_located(tmp_path):
    path = _write(tmp_path, "[dofs.a]\nmin = = 1\n")
    with pytest.raises(FormatError) as info:
        Rig.from_toml(path)
    assert info.value.path == str(path) and info.value.line == 2
    assert str(info.value).startswith(f"{path}:2:")


def test_toml_expression_error_is_located(tmp_path):
    text = RIG_TOML.replace("clamp(surprise, 0, 1)", "clamp(surprize, 0, 1)")
    path = _write(tmp_path, text)
    with pytest.raises(ExpressionError) as info:
        Rig.from_toml(path)
    err = info.value
    assert err.where == f"{path}:3:6"  # the string's opening column in the file
    assert err.column == 30 and "did you mean surprise" in err.message
    assert str(err).startswith(f"{path}:3:6: unknown DOF 'surprize'")
    path = _write(tmp_path, RIG_TOML.replace("DOF[2] * 0.3", "DOF[2] * "))
    with pytest.raises(ExpressionError) as info:
        Rig.from_toml(path)
    assert info.value.where.startswith(f"{path}:4:") and "unexpected end" in info.value.message


def _line_of(text: str, start: str) -> int:
    return 1 + next(i for i, line in enumerate(text.splitlines()) if line.startswith(start))


@pytest.mark.parametrize("old, new, located_at, fragment", [
    ("[dofs.cheek]\nmin = -1.0", "[dofs.cheek]\nminimum = -1.0", "[dofs.cheek]",
     "unknown key(s) 'minimum'"),
    ('[dofs."jaw.rx"]\nkind = "joint"', '[dofs."jaw.rx"]\nkind = "bone"', '[dofs."jaw.rx"]',
     "kind one of"),
    ("[dofs.cheek]\nmin = -1.0", "[dofs.cheek]\nmin = 2.0", "[dofs.cheek]",
     "expected min <= max"),
    ("[dofs.smile]\nkind", "[dofs.smile]\ndefault = 3\nkind", "[dofs.smile]",
     "outside its range"),
    ('"jaw.rx" = "jaw.x"', '"jaw.rx" = "jaw.w"', '"jaw.rx" =', "expected \"joint.axis\""),
    ("[groups.smile]\ncheek = 0.5", "[groups.smile]\ncheek = \"half\"", "[groups.smile]",
     "must be a number"),
    ("[morphs]", "[morphz]", "[morphz]", "unknown key 'morphz'"),
    ('smile = "Smile"', "smile = 1", "[morphs]", "expected [morphs] entries"),
])
def test_toml_schema_errors_are_located(tmp_path, old, new, located_at, fragment):
    assert old in RIG_TOML
    text = RIG_TOML.replace(old, new)
    path = _write(tmp_path, text)
    with pytest.raises(FormatError) as info:
        Rig.from_toml(path)
    assert fragment in str(info.value)
    assert info.value.path == str(path) and info.value.line == _line_of(text, located_at)


def test_toml_name_errors_are_located(tmp_path):
    path = _write(tmp_path, RIG_TOML.replace("[groups.smile]\ncheek", "[groups.smile]\ncheeks"))
    with pytest.raises(UnknownNameError) as info:
        Rig.from_toml(path)
    line = _line_of(RIG_TOML, "[groups.smile]")
    assert str(info.value).startswith(f"{path}:{line}") and "'cheeks'" in str(info.value)
    text = RIG_TOML.replace('"DOF[4] = DOF[2] * 0.3"', '"DOF[4] = DOF[2] * 0.3", "smile = DOF[4]"')
    path = _write(tmp_path, text)
    with pytest.raises(CycleError, match=f"{path}:2: DOF dependencies") as info:
        Rig.from_toml(path)
    assert set(info.value.cycle) == {"smile", "jaw_open", "jaw.rx"}


def test_merge_adds_a_subset_rig_to_a_characters_rig():
    base = face_rig()
    extra = Rig(DOFSet([DOF("cheek"), DOF("brow_up"), DOF("smile")]),
                [Group("cheek", {"brow_up": 0.5})], ["DOF[0] = DOF[2] * 0.25"])
    # cheek, a slave in the base rig, may take an expression; a second expression may not
    with pytest.raises(DuplicateNameError, match="'jaw_open' has an expression in both rigs"):
        base.merge(Rig(DOFSet([DOF("jaw_open")]), expressions=["jaw_open = 0"]))
    merged = base.merge(extra)
    x = base.dofs.values({"smile": 1.0, "surprise": 0.5})
    r = merged.resolve(x)
    # cheek = 0.25*smile (expression) + 0.5*smile (base group); brow = 0.8*0.5 + 0.5*cheek
    i = merged.dofs.index
    assert r[0, i("cheek")] == pytest.approx(0.75)
    assert r[0, i("brow_up")] == pytest.approx(0.4 + 0.375)
    assert merged.morph_bindings == base.morph_bindings
    with pytest.raises(DuplicateNameError, match="morph binding in both"):
        base.merge(Rig(DOFSet([DOF("smile")]), morph_bindings={"smile": "Other"}))
    with pytest.raises(CycleError):
        base.merge(Rig(DOFSet([DOF("smile"), DOF("jaw.rx")]), expressions=["smile = DOF[1]"]))


def test_toml_file_problems_are_located(tmp_path):
    with pytest.raises(FormatError, match="file not found"):
        Rig.from_toml(tmp_path / "missing.toml")
    path = tmp_path / "bad.toml"
    path.write_bytes(b'[dofs."caf\xe9"]\n')
    with pytest.raises(FormatError, match=f"^{path}:1:11: expected UTF-8 text"):
        Rig.from_toml(path)
    path.write_text('[dofs.a]\nmin = 0\n\n[groups.a]\nb = [0.5,\n')
    with pytest.raises(FormatError, match=f"^{path}:5:10: invalid TOML"):
        Rig.from_toml(path)


def test_toml_expression_table_and_item_errors_are_located(tmp_path):
    text = '[dofs.a]\n[dofs.b]\n\n[expressions]\nb = "a * nope"\n'
    path = _write(tmp_path, text)
    with pytest.raises(ExpressionError) as info:
        Rig.from_toml(path)
    assert info.value.where == f"{path}:5:6"  # the expression's first character
    path = _write(tmp_path, RIG_TOML.replace('"DOF[4] = DOF[2] * 0.3",', '"DOF[4] = DOF[2]", 3,'))
    with pytest.raises(FormatError, match="expected strings") as info:
        Rig.from_toml(path)
    assert (info.value.line, info.value.col) == (4, 24)  # the item that is no string
