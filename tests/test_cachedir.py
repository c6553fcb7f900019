"""The one cache folder (facer.cachedir): where it is, entries, best-effort atomic writes, and
the layer it sits at (below every cache that uses it)."""

import ast
import hashlib
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from facer.cachedir import cache_file, cache_root, load_array, save_array, write_entry


def test_round_trip_and_rejects_mismatch_or_damage(tmp_path, monkeypatch):
    monkeypatch.setenv("FACER_CACHE_DIR", str(tmp_path))
    path = cache_file("thing", hashlib.sha1(b"key"))
    assert path.parent == tmp_path and path.name.startswith("thing-")
    a = np.arange(12, dtype=np.uint8).reshape(3, 4)
    assert save_array(path, a)
    np.testing.assert_array_equal(load_array(path, (3, 4), np.uint8), a)
    assert load_array(path, (4, 3), np.uint8) is None
    assert load_array(path, (3, 4), np.float32) is None
    path.write_bytes(b"not an npy file")
    assert load_array(path, (3, 4), np.uint8) is None
    assert [p.name for p in tmp_path.iterdir()] == [path.name]     # no parts left over


def test_empty_cache_dir_switches_caching_off(monkeypatch):
    monkeypatch.setenv("FACER_CACHE_DIR", "")
    assert cache_root() is None
    assert cache_file("thing", hashlib.sha1(b"key")) is None
    assert save_array(None, np.zeros(2)) is False            # nothing to write, no error
    assert load_array(None, (2,), np.float64) is None


def test_the_default_folder(monkeypatch, tmp_path):
    monkeypatch.delenv("FACER_CACHE_DIR", raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    assert cache_root() == tmp_path / "facer"
    monkeypatch.delenv("XDG_CACHE_HOME")
    assert cache_root() == Path.home() / ".cache" / "facer"
    name = cache_file("x", "0123456789abcdef" * 4, 24, ".arrays").name
    assert name == "x-0123456789abcdef01234567.arrays"


def test_an_unwritable_cache_only_costs_time(tmp_path, monkeypatch):
    from facer.io.facecache import cached_arrays

    blocker = tmp_path / "a-file"
    blocker.write_text("x")
    monkeypatch.setenv("FACER_CACHE_DIR", str(blocker / "cache"))  # a folder under a file
    path = cache_file("thing", hashlib.sha1(b"key"))
    assert save_array(path, np.zeros(2)) is False
    assert load_array(path, (2,), np.float64) is None
    got = cached_arrays("thing", hashlib.sha1(b"k"), lambda: {"a": np.arange(3)})
    np.testing.assert_array_equal(got["a"], np.arange(3))


def test_a_failed_write_leaves_nothing(tmp_path, monkeypatch):
    monkeypatch.setenv("FACER_CACHE_DIR", str(tmp_path))
    path = cache_file("thing", hashlib.sha1(b"key"))

    def full(tmp):
        tmp.write_bytes(b"half")
        raise OSError(28, "No space left on device")

    def broken(tmp):
        raise ValueError("not storable")

    assert write_entry(path, full) is False
    with pytest.raises(ValueError):
        write_entry(path, broken)           # a writer's own bug is not hidden
    assert list(tmp_path.iterdir()) == []


def test_every_cache_shares_the_folder(tmp_path, monkeypatch):
    from facer.identity import cache, random_identity
    from facer.io.facecache import cached_arrays
    from facer.render import topology

    monkeypatch.setenv("FACER_CACHE_DIR", str(tmp_path))
    assert cache.cache_path(random_identity(1), 4000).parent == tmp_path
    cached_arrays("face", hashlib.sha1(b"k"), lambda: {"a": np.arange(3)})
    topology.clear_memory()
    topology.near_open_edges(np.array([[0, 1, 2], [1, 3, 2]]), 1)
    topology.clear_memory()
    assert sorted(p.name.split("-")[0] for p in tmp_path.iterdir()) == ["face", "open"]


def test_the_folder_rule_sits_below_every_cache():
    code = "import sys, facer.cachedir; print('numpy' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"
    # the numeric core (the built-in face, identities) reaches it without io/ or render/
    root = Path(__file__).resolve().parents[1] / "facer"
    for sub in ("face", "identity"):
        for f in sorted((root / sub).glob("*.py")):
            for node in ast.walk(ast.parse(f.read_text())):
                if isinstance(node, ast.ImportFrom) and node.module:
                    assert not node.module.startswith(("facer.io", "facer.render")), \
                        f"{f.name}: from {node.module}"
                elif isinstance(node, ast.Import):
                    for alias in node.names:
                        assert not alias.name.startswith(("facer.io", "facer.render")), \
                            f"{f.name}: import {alias.name}"
