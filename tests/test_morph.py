import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from facer.errors import ShapeError, UnknownNameError
from facer.morph import Combination, InBetween, MorphSet, MorphTarget

N, K = 200, 6


def make_set(seed=0, n=N, k=K, channels=True):
    rng = np.random.default_rng(seed)
    base = rng.normal(size=(n, 3))
    normals = rng.normal(size=(n, 3))
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    targets = []
    for i in range(k):
        idx = rng.choice(n, n // 5, replace=False)
        ch = {"wrinkle": rng.random(len(idx)) * 0.6} if channels else {}
        targets.append(MorphTarget(f"t{i}", idx, rng.normal(size=(len(idx), 3)) * 0.1,
                                   rng.normal(size=(len(idx), 3)) * 0.1, ch))
    base_ch = {"wrinkle": np.zeros(n), "blush": np.full(n, 0.1)} if channels else {}
    return MorphSet(base, normals, targets, base_ch), targets


def seed_loop(ms, targets, w):
    """The straightforward per-target loop of the course's morph blend (one frame)."""
    p = ms.base_points.copy()
    nrm = ms.base_normals.copy()
    ch = ms.base_channels.copy()
    for k, t in enumerate(targets):
        p[t.indices] += w[k] * t.positions
        nrm[t.indices] += w[k] * t.normals
        for name, d in t.channels.items():
            ch[t.indices, ms.channel_names.index(name)] += w[k] * d
    nrm /= np.linalg.norm(nrm, axis=1, keepdims=True)
    return p, nrm, np.clip(ch, 0, 1)


def test_blend_matches_seed_loop_per_frame():
    ms, targets = make_set()
    rng = np.random.default_rng(1)
    w = rng.uniform(-0.5, 1.5, size=(7, K))
    b = ms.blend(w)
    assert b.points.shape == (7, N, 3) and b.normals.shape == (7, N, 3)
    assert b.channels.shape == (7, N, 2) and b.channel_names == ("wrinkle", "blush")
    for f in range(7):
        p, nrm, ch = seed_loop(ms, targets, w[f])
        np.testing.assert_allclose(b.points[f], p, atol=2e-5)
        np.testing.assert_allclose(b.normals[f], nrm, atol=2e-5)
        np.testing.assert_allclose(b.channels[f], ch, atol=2e-6)


def test_single_frame_is_batch_of_one():
    ms, _ = make_set()
    w = np.linspace(0, 1, K)
    np.testing.assert_array_equal(ms.blend(w).points, ms.blend(w[None]).points)


weights = arrays(np.float64, (3, K), elements=st.floats(-2, 2, allow_nan=False))


@settings(max_examples=30, deadline=None)
@given(weights, weights, st.floats(-3, 3))
def test_blend_is_linear_in_weights(a, b, s):
    ms, _ = make_set(channels=False)
    base = ms.base_points
    pa, pb = ms.blend(a).points - base, ms.blend(b).points - base
    pab = ms.blend(a + s * b).points - base
    np.testing.assert_allclose(pab, pa + s * pb, atol=2e-4)


@settings(max_examples=10, deadline=None)
@given(st.integers(0, 1000), st.integers(1, 5))
def test_zero_weights_give_base(seed, frames):
    ms, _ = make_set(seed)
    b = ms.blend(np.zeros((frames, K)))
    np.testing.assert_allclose(b.points, np.broadcast_to(ms.base_points, b.points.shape), atol=1e-6)
    np.testing.assert_allclose(b.normals, np.broadcast_to(ms.base_normals, b.normals.shape),
                               atol=1e-6)
    np.testing.assert_allclose(b.channels[..., 1], 0.1, atol=1e-7)


def test_channels_clamped_to_unit_range():
    ms, _ = make_set()
    b = ms.blend(np.full(K, 5.0))
    assert b.channels.max() <= 1.0 and b.channels.min() >= 0.0
    assert b.channels[..., 0].max() == pytest.approx(1.0)
    b = ms.blend(np.full(K, -5.0))
    assert b.channels[..., 0].min() == 0.0


def test_from_dense_keeps_only_moved_vertices():
    rng = np.random.default_rng(3)
    base = rng.normal(size=(50, 3))
    target = base.copy()
    target[[3, 17, 40]] += [[0, 1, 0], [1e-9, 0, 0], [0, 0, -2]]
    t = MorphTarget.from_dense("x", base, target, tol=1e-6)
    np.testing.assert_array_equal(t.indices, [3, 40])
    np.testing.assert_allclose(t.dense_positions(50), target - base, atol=1e-8)
    ch = np.zeros(50)
    ch[17] = 0.5
    t2 = MorphTarget.from_dense("y", base, target, channels={"blush": ch}, tol=1e-6)
    np.testing.assert_array_equal(t2.indices, [3, 17, 40])


def test_target_indices_sorted_with_their_deltas():
    t = MorphTarget("x", [5, 1, 3], [[5, 5, 5], [1, 1, 1], [3, 3, 3]])
    np.testing.assert_array_equal(t.indices, [1, 3, 5])
    np.testing.assert_array_equal(t.positions[:, 0], [1, 3, 5])


def test_validation_errors():
    base = np.zeros((10, 3))
    normals = np.tile([0, 0, 1.0], (10, 1))
    with pytest.raises(ShapeError, match=r"positions: expected shape \(2, 3\), got \(2, 2\)"):
        MorphTarget("x", [0, 1], np.zeros((2, 2)))
    with pytest.raises(ShapeError, match="appears more than once"):
        MorphTarget("x", [1, 1], np.zeros((2, 3)))
    with pytest.raises(ShapeError, match="out of range for a base of 10"):
        MorphSet(base, normals, [MorphTarget("x", [12], np.zeros((1, 3)))])
    with pytest.raises(UnknownNameError, match="unknown channel 'blush'"):
        MorphSet(base, normals, [MorphTarget("x", [1], np.zeros((1, 3)), channels={"blush": [1]})],
                 {"wrinkle": np.zeros(10)})
    with pytest.raises(ShapeError, match="morph weights"):
        MorphSet(base, normals, [MorphTarget("x", [1], np.ones((1, 3)))]).blend(np.zeros((1, 2)))


def test_inbetween_path_is_piecewise_linear():
    base = np.zeros((3, 3))
    normals = np.tile([0, 0, 1.0], (3, 1))
    full = MorphTarget("open", [0], [[0, 2.0, 0]])
    mid = MorphTarget("open_half", [0, 1], [[0, 0.5, 0], [1.0, 0, 0]])   # at weight 0.5
    ms = MorphSet(base, normals, [full], inbetweens=[InBetween("open", 0.5, mid)])
    w = np.array([[0.0], [0.25], [0.5], [0.75], [1.0], [1.5]])
    p = ms.blend(w).points
    np.testing.assert_allclose(p[:, 0, 1], [0, 0.25, 0.5, 1.25, 2.0, 3.5], atol=1e-6)
    np.testing.assert_allclose(p[:, 1, 0], [0, 0.5, 1.0, 0.5, 0.0, -1.0], atol=1e-6)


def test_combination_corrective_product_and_min():
    base = np.zeros((2, 3))
    normals = np.tile([0, 0, 1.0], (2, 1))
    a = MorphTarget("a", [0], [[1.0, 0, 0]])
    b = MorphTarget("b", [0], [[0, 1.0, 0]])
    fix = MorphTarget("fix", [1], [[0, 0, 1.0]])
    for mode, expect in (("product", [0, 0, 0.25, 1.0]), ("min", [0, 0, 0.5, 1.0])):
        ms = MorphSet(base, normals, [a, b],
                      combinations=[Combination("ab", ("a", "b"), fix, mode)])
        w = np.array([[0, 0], [1, 0], [0.5, 0.5], [1, 1]], dtype=float)
        np.testing.assert_allclose(ms.blend(w).points[:, 1, 2], expect, atol=1e-6)
    with pytest.raises(UnknownNameError):
        MorphSet(base, normals, [a], combinations=[Combination("ab", ("a", "c"), fix)])


# -- the two blend kernels -------------------------------------------------------------------

KERNELS = ("csr", "blocked")


def mixed_set(n=3000, seed=5):
    """Region targets (dense blocks), scattered sparse targets (sparse blocks), a target
    without normals, in-betweens and a corrective, two channels."""
    rng = np.random.default_rng(seed)
    base = rng.normal(size=(n, 3))
    normals = rng.normal(size=(n, 3))
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    targets = []
    for i in range(6):                              # contiguous regions
        a = int(rng.integers(0, n - 400))
        idx = np.arange(a, a + int(rng.integers(50, 400)))
        targets.append(MorphTarget(f"r{i}", idx, rng.normal(size=(len(idx), 3)) * 0.1,
                                   rng.normal(size=(len(idx), 3)) * 0.1,
                                   {"wrinkle": rng.random(len(idx)) * 0.5}))
    for i in range(40):                             # a few scattered vertices each
        idx = rng.choice(n, n // 200, replace=False)
        targets.append(MorphTarget(f"s{i}", idx, rng.normal(size=(len(idx), 3)) * 0.1,
                                   rng.normal(size=(len(idx), 3)) * 0.1,
                                   {"blush": rng.random(len(idx)) * 0.5}))
    idx = rng.choice(n, n // 10, replace=False)     # moves points only
    targets.append(MorphTarget("p", idx, rng.normal(size=(len(idx), 3)) * 0.1))
    mid = MorphTarget("r0_half", targets[0].indices, targets[0].positions * 0.7,
                      targets[0].normals * 0.3)
    fix = MorphTarget("fix", idx[:50], rng.normal(size=(50, 3)) * 0.1, rng.normal(size=(50, 3)))
    ms = MorphSet(base, normals, targets, {"wrinkle": np.zeros(n), "blush": np.full(n, 0.2)},
                  inbetweens=[InBetween("r0", 0.4, mid)],
                  combinations=[Combination("r1_s0", ("r1", "s0"), fix)])
    return ms, targets


def loop_with_shapes(ms, a):
    """Per-shape loop over the activations (targets, in-betweens, combinations) of one frame."""
    shapes = list(ms.targets) + [ib.shape for ib in ms.inbetweens] + [
        c.shape for c in ms.combinations]
    p = ms.base_points.copy()
    nrm = ms.base_normals.copy()
    ch = ms.base_channels.copy()
    for k, t in enumerate(shapes):
        p[t.indices] += a[k] * t.positions
        if t.normals is not None:
            nrm[t.indices] += a[k] * t.normals
        for name, d in t.channels.items():
            ch[t.indices, ms.channel_names.index(name)] += a[k] * d
    nrm /= np.maximum(np.linalg.norm(nrm, axis=1, keepdims=True), 1e-12)
    return p, nrm, np.clip(ch, 0, 1)


def test_mixed_set_has_dense_and_sparse_blocks():
    ms, _ = mixed_set()
    for attr in (ms._P, ms._N, ms._C):
        kinds = {b.d is not None for b in attr.blocks()}
        assert kinds == {True, False}


@pytest.mark.parametrize("kernel", KERNELS)
@pytest.mark.parametrize("frames", [1, 5, 16, 37, 300])
def test_kernels_match_the_per_shape_loop(kernel, frames):
    ms, _ = mixed_set()
    rng = np.random.default_rng(frames)
    w = rng.uniform(-0.3, 1.3, size=(frames, len(ms.names)))
    a = ms.activations(w)
    b = ms._blend(a, kernel)
    for arr, width in ((b.points, 3), (b.normals, 3), (b.channels, 2)):
        assert arr.shape == (frames, ms.n_vertices, width) and arr.dtype == np.float32
        assert arr.flags.c_contiguous
    for f in sorted({0, frames // 2, frames - 1}):
        p, nrm, ch = loop_with_shapes(ms, a[f])
        np.testing.assert_allclose(b.points[f], p, atol=2e-5)
        np.testing.assert_allclose(b.normals[f], nrm, atol=2e-5)
        np.testing.assert_allclose(b.channels[f], ch, atol=2e-6)


def test_blend_picks_a_kernel_by_frame_count_with_one_result():
    ms, _ = mixed_set()
    w = np.random.default_rng(2).random((40, len(ms.names)))
    for frames in (1, 15, 16, 40):
        b = ms.blend(w[:frames])
        ref = ms._blend(ms.activations(w[:frames]), "csr")
        np.testing.assert_allclose(b.points, ref.points, atol=1e-5)
        np.testing.assert_allclose(b.normals, ref.normals, atol=1e-5)
        np.testing.assert_allclose(b.channels, ref.channels, atol=1e-6)


def test_blocks_tile_the_vertices_and_hold_the_packed_values():
    ms, _ = mixed_set()
    for attr in (ms._P, ms._N, ms._C):
        blocks = attr.blocks()
        assert blocks[0].v0 == 0 and blocks[-1].v1 == ms.n_vertices
        assert all(a.v1 == b.v0 for a, b in zip(blocks, blocks[1:]))
        dense = attr.csr.toarray()
        wd = attr.width
        for b in blocks:
            rows = dense[b.v0 * wd:b.v1 * wd]           # vertex-major rows of this range
            w = b.v1 - b.v0
            if b.d is None:
                got = b.csr.toarray()
            else:
                assert b.cols[-1] == attr.csr.shape[1] - 1      # the base is always there
                untouched = np.setdiff1d(np.arange(dense.shape[1]), b.cols)
                assert not rows[:, untouched].any()
                got = np.zeros_like(rows)
                got[:, b.cols] = b.d.T
            if attr.planar:                                   # component-major rows
                got = got.reshape(wd, w, -1).transpose(1, 0, 2).reshape(wd * w, -1)
            np.testing.assert_array_equal(got, rows)


def test_blocked_sub_products_stay_small():
    from facer.morphpack import SERIAL_MNK, TILE_FRAMES
    ms, _ = mixed_set()
    for attr in (ms._P, ms._N, ms._C):
        for b in attr.blocks():
            if b.d is not None:
                k, m = b.d.shape
                assert m % b.nc == 0 and TILE_FRAMES % b.tc == 0
                assert b.tc * (m // b.nc) * k <= SERIAL_MNK or b.nc == m


@pytest.mark.parametrize("kernel", KERNELS)
def test_kernels_without_channels_or_targets(kernel):
    rng = np.random.default_rng(4)
    base = rng.normal(size=(70, 3))
    normals = rng.normal(size=(70, 3))
    ms = MorphSet(base, normals)
    b = ms._blend(ms.activations(np.zeros((20, 0))), kernel)
    assert b.channels.shape == (20, 70, 0)
    np.testing.assert_allclose(b.points, np.broadcast_to(base, (20, 70, 3)), atol=1e-6)
    np.testing.assert_allclose(b.normals, np.broadcast_to(ms.base_normals, (20, 70, 3)),
                               atol=1e-6)


@pytest.mark.parametrize("kernel", KERNELS)
def test_a_cancelled_normal_stays_zero(kernel):
    base = np.zeros((4, 3))
    normals = np.tile([0, 0, 1.0], (4, 1))
    t = MorphTarget("flat", [1], [[0, 0, 0.5]], [[0, 0, -1.0]])
    ms = MorphSet(base, normals, [t])
    b = ms._blend(ms.activations(np.ones((20, 1))), kernel)
    assert np.isfinite(b.normals).all()
    np.testing.assert_array_equal(b.normals[:, 1], 0.0)
    np.testing.assert_allclose(b.normals[:, 0], [[0, 0, 1.0]] * 20)


def test_unknown_kernel_is_refused():
    ms, _ = make_set()
    with pytest.raises(ValueError, match="expected 'csr' or 'blocked'"):
        ms._blend(ms.activations(np.zeros(K)), "dense")


@pytest.mark.parametrize("threads", [1, 3])
def test_blocked_kernel_splits_over_threads_with_one_result(monkeypatch, threads):
    import facer.morphpack as morphpack
    ms, _ = mixed_set()
    a = ms.activations(np.random.default_rng(8).random((33, len(ms.names))))
    ref = ms._blend(a, "csr")
    monkeypatch.setattr(morphpack, "threads", lambda: 2)
    two = ms._blend(a, "blocked")
    monkeypatch.setattr(morphpack, "threads", lambda: threads)
    pieces = ms._N.blocked_tasks(np.ones((1, ms.n_shapes + 1), np.float32),
                                 np.empty((1, ms.n_vertices, 3), np.float32), "normalise", threads)
    assert len(pieces) == threads
    b = ms._blend(a, "blocked")
    for got, want, exact in ((b.points, ref.points, two.points),
                             (b.normals, ref.normals, two.normals),
                             (b.channels, ref.channels, two.channels)):
        np.testing.assert_allclose(got, want, atol=1e-5)
        np.testing.assert_array_equal(got, exact)       # a block's result is the thread's own


def _blend_in_child(ms, a, queue):
    queue.put(ms._blend(a, "blocked").points)


@pytest.mark.skipif(not hasattr(__import__("os"), "fork"), reason="needs fork")
def test_blocked_kernel_works_in_a_forked_child(monkeypatch):
    import multiprocessing

    import facer.morphpack as morphpack
    monkeypatch.setattr(morphpack, "threads", lambda: 2)
    ms, _ = mixed_set()
    a = ms.activations(np.random.default_rng(9).random((20, len(ms.names))))
    ref = ms._blend(a, "blocked").points                # the parent's pool exists now
    ctx = multiprocessing.get_context("fork")
    queue = ctx.Queue()
    child = ctx.Process(target=_blend_in_child, args=(ms, a, queue))
    child.start()
    got = queue.get(timeout=60)
    child.join(timeout=60)
    assert child.exitcode == 0
    np.testing.assert_array_equal(got, ref)


# -- a set rebuilt from its packed arrays ------------------------------------------------------

@pytest.mark.parametrize("kernel", KERNELS)
def test_set_from_packed_arrays_equals_the_packed_set(kernel):
    ms, targets = make_set(3)
    packed = {k: v.copy() for k, v in ms.packed_arrays().items()}
    base_ch = {"wrinkle": np.zeros(N), "blush": np.full(N, 0.1)}
    again = MorphSet(ms.base_points, ms.base_normals, targets, base_ch, packed=packed)
    assert again.names == ms.names and again.channel_names == ms.channel_names
    for k, v in again.packed_arrays().items():
        np.testing.assert_array_equal(v, ms.packed_arrays()[k])
    w = np.random.default_rng(4).random((5, K))
    a, b = ms._blend(ms.activations(w), kernel), again._blend(again.activations(w), kernel)
    for field in ("points", "normals", "channels"):
        np.testing.assert_array_equal(getattr(a, field), getattr(b, field))
    p, nrm, ch = seed_loop(ms, targets, w[2])
    np.testing.assert_allclose(b.points[2], p, atol=1e-5)
    np.testing.assert_allclose(b.channels[2], ch, atol=1e-6)


def test_packed_arrays_of_another_set_are_refused():
    ms, targets = make_set(3)
    packed = ms.packed_arrays()
    base_ch = {"wrinkle": np.zeros(N), "blush": np.full(N, 0.1)}
    with pytest.raises(ShapeError, match=r"packed morph set P: expected float32 CSR arrays "
                                         r"of a \(600, 6\) matrix"):
        MorphSet(ms.base_points, ms.base_normals, targets[:-1], base_ch, packed=packed)
    with pytest.raises(ShapeError, match="expected array 'C_data', got only"):
        MorphSet(ms.base_points, ms.base_normals, targets, base_ch,
                 packed={k: v for k, v in packed.items() if k != "C_data"})


def test_sorted_targets_keep_copies_of_their_arrays():
    idx, pos = np.array([1, 4, 9]), np.ones((3, 3))
    t = MorphTarget("x", idx, pos, pos.copy())
    pos[:] = 5.0
    idx[0] = 2
    np.testing.assert_array_equal(t.positions, np.ones((3, 3)))
    np.testing.assert_array_equal(t.indices, [1, 4, 9])
    with pytest.raises(ShapeError, match="vertex 4 appears more than once"):
        MorphTarget("y", [4, 1, 4], np.zeros((3, 3)))
