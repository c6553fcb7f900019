"""The glTF consumers exports are checked with: the Khronos glTF-Validator and three.js, run
with node from ``.node/`` (``make node-tools`` installs them; ``$FACER_NODE_MODULES`` points
elsewhere). A missing tool fails the test that needs it, with the command that installs it."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
SCRIPTS = ROOT / "scripts" / "gltf"


def node_modules() -> Path:
    node = shutil.which("node")
    if node is None:
        pytest.fail("node is not installed: the glTF consumer tests need it (make node-tools "
                    "installs nodejs with apt-get when run as root)")
    root = Path(os.environ.get("FACER_NODE_MODULES", ROOT / ".node" / "node_modules"))
    missing = [p for p in ("gltf-validator", "three") if not (root / p).is_dir()]
    if missing:
        pytest.fail(f"{', '.join(missing)} not found in {root}: run `make node-tools`")
    return root


def _node(script: str, *args: str) -> str:
    env = dict(os.environ, FACER_NODE_MODULES=str(node_modules()))
    proc = subprocess.run(["node", str(SCRIPTS / script), *args], capture_output=True,
                          text=True, env=env, timeout=300)
    if proc.returncode != 0:
        pytest.fail(f"node {script} failed ({proc.returncode}): {proc.stderr.strip()[-2000:]}")
    return proc.stdout


def validate(*paths) -> list[dict]:
    """The validator's reports, one per file: errors, warnings, infos, messages."""
    return json.loads(_node("validate.mjs", *map(str, paths)))


def assert_valid(*paths) -> list[dict]:
    """0 errors and 0 warnings from the Khronos validator on every file."""
    reports = validate(*paths)
    for r in reports:
        bad = [m for m in r["messages"] if m["severity"] in ("error", "warning")]
        assert r["errors"] == 0 and r["warnings"] == 0, (r["file"], bad[:10])
    return reports


def three_frames(path, animation: str | None, times) -> list[list[dict]]:
    """What three.js shows: for each time, each mesh's world positions ``(n, 3)`` in metres
    (``AnimationMixer.setTime``, ``SkinnedMesh.getVertexPosition`` + ``matrixWorld``)."""
    out = json.loads(_node("three_play.mjs", str(path), animation or "-",
                           *[repr(float(t)) for t in times]))
    return [[dict(m, positions=np.array(m["positions"]).reshape(-1, 3)) for m in frame]
            for frame in out["frames"]]
