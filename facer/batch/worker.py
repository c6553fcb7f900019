"""Rendering items: what runs in a worker process (of the local pool or a Dask worker).

    results = render_chunk(sweep, items, out=None)   # [(id, {relative path: bytes}), ...]
    render_chunk(sweep, items, out="dataset/")        # writes them itself: [(id, None), ...]

A worker keeps what is costly to make between items (module state, one copy per process):
built faces (per identity and resolution: the last :data:`KEEP_FACES` used), and with each
face its scenes and mask renderers (per size and anti-aliasing; the camera is re-aimed per
item), emotion planes and AU reader. An identity of the identity space is built by
:func:`facer.identity.identity_face`, which also keeps its warped arrays on disk (the render
cache's folder), so another worker or a later run loads it instead of warping again. A scene
re-aimed gives the same pixels as a new one, and a face loaded from the disk cache the pixels
of one built (tests check), so what a worker rendered before never changes an item's bytes.

Files of an item, in the order they are written (the label last: its presence marks the item
done): ``images/<id>.png`` (stills) or ``clips/<id>.mp4``, ``masks/<id>.png`` (stills) or
``masks/<id>/<frame>.png`` (clips), ``labels/<id>.json`` (one line of ``labels.jsonl``).
Masks come out of the picture's own pass (``Scene(..., ids=True)``: the part ids are its
alpha) unless the scene cannot draw them there (FXAA, parts of opacity 0.5..1:
:func:`~facer.render.masks.ids_problem`); then a mask pass of its own
(:class:`~facer.render.masks.PartMasks`) draws them, and gives the depth that tells which
landmarks are hidden. Otherwise the picture's own depth (:meth:`~facer.render.scene.Scene.depth`)
serves.

Faces carry the render DOFs (:func:`facer.renderdofs.with_render_dofs`, as ``facer play``
gives them), so a clip may key the lights, the skin's tint and the camera; labels give the
camera each picture or frame was drawn from.

Face resolution: the built-in face is built at :func:`auto_resolution` skin vertices for the
image unless the sweep gives ``resolution``: about 0.08 per pixel of the image's shorter side
squared (18 000 at 480 pixels, the default face), rounded to 1000, within the face's range.
"""

from __future__ import annotations

import hashlib
import io
import json
import os
import tempfile
from collections import OrderedDict
from pathlib import Path

import numpy as np

from facer.batch.items import Item
from facer.batch.labels import AUReader, camera_labels, head_pose, round_floats
from facer.batch.sweep import Sweep, parse_point
from facer.renderdofs import DEFAULTS as _RENDER_DEFAULTS
from facer.renderdofs import RENDER_DOF_NAMES, render_values, with_render_dofs

__all__ = ["render_chunk", "render_item", "auto_resolution", "face_resolution",
           "write_files", "clear_caches"]

_FACES: OrderedDict = OrderedDict()   # face key -> _Kept, the last KEEP_FACES used
_SPECS: dict = {}                     # (identity spec, base) -> identity_of(...)
KEEP_FACES = 8
RES_PER_PIXEL2 = 0.078


class _Kept:
    """A built face and what is made from it: scenes with their mask renderers (by size,
    anti-aliasing and masks), the AU reader and emotion planes (by method)."""

    def __init__(self, face, label: dict) -> None:
        self.face = face
        self.label = label
        self.scenes: dict = {}
        self.reader = None
        self.planes: dict = {}

    def close(self) -> None:
        for scene, masks in self.scenes.values():
            if masks is not None:
                masks.close()
            scene.close()
        self.scenes.clear()


def auto_resolution(size) -> int:
    """Skin vertices of the built-in face for an image of ``size`` (W, H)."""
    from facer.face import MAX_RESOLUTION, MIN_RESOLUTION

    side = min(int(size[0]), int(size[1]))
    res = int(round(RES_PER_PIXEL2 * side * side / 1000.0)) * 1000
    return int(min(max(res, MIN_RESOLUTION), MAX_RESOLUTION))


def face_resolution(sweep: Sweep) -> int:
    return sweep.resolution if sweep.resolution is not None else auto_resolution(sweep.size)


def clear_caches() -> None:
    """Close the kept scenes and forget kept faces (tests; a worker keeps them)."""
    for kept in _FACES.values():
        kept.close()
    _FACES.clear()
    _SPECS.clear()


def _identity(sweep: Sweep, spec: str):
    """``identity_of(spec)`` of the sweep, kept (a named identity's file is read once)."""
    from facer.batch.sweep import identity_of

    key = (spec, str(sweep.base))
    hit = _SPECS.get(key)
    if hit is None:
        if len(_SPECS) >= 4096:
            _SPECS.clear()
        hit = _SPECS[key] = identity_of(spec, sweep.base)
    return hit


def _kept(sweep: Sweep, spec: str) -> tuple[_Kept, dict]:
    """The kept face of identity ``spec`` and the item's ``identity`` label."""
    kind, ident, path = _identity(sweep, spec)
    res = face_resolution(sweep)
    if kind == "face":
        key: tuple = ("face", str(path))
    elif kind == "identity" and not ident.is_default:
        key = ("identity", ident.digest(), res)
    else:
        key = ("builtin", res)
    kept = _FACES.get(key)
    if kept is None:
        if kind == "face":
            from facer.io.faces import load_face

            face = load_face(path)
            label = {"name": face.name, "file": spec, "sha256": _file_hash(path)}
        else:
            from facer.face import builtin_face

            face = builtin_face(res) if key[0] == "builtin" else builtin_face(res, identity=ident)
            label = {"resolution": res}
        label.update(vertices=int(face.mesh.n_vertices),
                     triangles=int(len(face.mesh.triangles)))
        # clips may key the lights, the skin's tint and the camera, as in facer play
        kept = _FACES[key] = _Kept(with_render_dofs(face), label)
        while len(_FACES) > KEEP_FACES:
            _FACES.popitem(last=False)[1].close()
    else:
        _FACES.move_to_end(key)
    if kind == "face":
        carried = getattr(kept.face, "identity", None)   # a facer export carries its own
        label = dict(kept.label)
        if carried is not None:
            label["values"] = dict(carried.values)
        return kept, label
    if kind == "builtin":
        from facer.identity.params import Identity

        name, values = "builtin", Identity().values
    else:
        name, values = ident.name, ident.values
    label = {"name": name}
    if path is not None and not spec.strip() == ident.name:   # FILE.toml: the file given
        label["file"] = spec
    label.update(values=dict(values), **kept.label)
    return kept, label


def _file_hash(path: Path) -> str:
    h = hashlib.sha256()
    files = [path] if path.is_file() else sorted(q for q in path.rglob("*") if q.is_file())
    for f in files:
        h.update(f.read_bytes())
    return h.hexdigest()


def _scene(sweep: Sweep, kept: _Kept, size):
    key = (tuple(size), sweep.aa, sweep.masks)
    hit = kept.scenes.get(key)
    if hit is None:
        from facer.render.masks import PartMasks, ids_problem
        from facer.render.scene import Scene

        in_picture = sweep.masks and ids_problem(kept.face, sweep.aa) is None
        scene = Scene(kept.face, camera="front", size=size, aa=sweep.aa, ids=in_picture)
        masks = PartMasks(scene) if sweep.masks and not in_picture else None
        hit = kept.scenes[key] = (scene, masks)
    return hit


def _ids_and_depth(sweep: Sweep, scene, masks, frame, i: int = 0):
    """(part ids ``(H, W) uint8`` or None without masks, window depth) of frame ``i`` just
    rendered by ``scene``: from the picture's pass, or from the mask pass ``masks``."""
    if masks is not None:
        return masks.render(frame, i)
    return (scene.part_ids() if sweep.masks else None), scene.depth()


def _reader(kept: _Kept):
    face = kept.face
    if face.au_map is None:
        return None
    if kept.reader is None:
        kept.reader = AUReader(face.au_map, face.dofs)
    return kept.reader


def _plane(kept: _Kept, method):
    hit = kept.planes.get(method)
    if hit is None:
        from facer.emotion import EmotionPlane

        hit = kept.planes[method] = EmotionPlane.for_character(kept.face, method=method)
    return hit


def _expression(sweep: Sweep, kept: _Kept, spec: str):
    """``(values (T, K) or None, requested AUs {key: value} or None, extra labels, clip)``:
    T = 1 values for a pose; a clip spec gives its Clip instead."""
    from facer.errors import FacerError

    face = kept.face
    dofs = face.dofs
    form, _, rest = spec.partition(":")
    extra: dict = {}
    if spec == "neutral":
        return dofs.defaults[None].copy(), {}, extra, None
    if form == "clip":
        from facer.io.clips import load_clip

        return None, None, extra, load_clip(sweep.resolve(rest), face)
    if face.au_map is None:
        raise FacerError(f"face {face.name!r} has no AU map, so {spec!r} cannot move it")
    if form == "preset":
        from facer.emotion import load_presets, preset_values

        name, _, variant = rest.partition(":")
        preset = load_presets()[name]
        shown = preset.variant(variant) if variant else preset
        extra = {"valence": preset.at[0], "arousal": preset.at[1],
                 "preset_weights": {name: 1.0}}
        return preset_values(preset, face, variant or None)[None], dict(shown.aus), extra, None
    if form == "aus":
        from facer.facs import parse_code

        aus = parse_code(rest)
        return face.au_map.to_values(aus, dofs), aus, extra, None
    if form == "at":
        from facer.emotion import load_presets

        point = np.array([parse_point(rest)])
        plane = _plane(kept, sweep.method)
        values = plane.blend(point)
        if plane.dof_names != dofs.names:
            values = dofs.remap(values, plane.dof_names)
        w = plane.weights(point)[0]
        presets = load_presets()
        weights = {n: float(x) for n, x in zip(plane.names, w) if x > 0}
        aus: dict[str, float] = {}
        for n, x in weights.items():
            for k, v in presets[n].aus.items() if n in presets else ():
                aus[k] = aus.get(k, 0.0) + x * v
        extra = {"valence": float(point[0, 0]), "arousal": float(point[0, 1]),
                 "preset_weights": weights}
        return values, aus, extra, None
    raise FacerError(f"unknown expression spec {spec!r}")


def _view(scene) -> tuple[np.ndarray, float]:
    cam = scene.vtk_camera
    m = cam.GetViewTransformMatrix()
    V = np.array([[m.GetElement(r, c) for c in range(4)] for r in range(4)])
    return V, float(cam.GetViewAngle())


def _camera(scene) -> tuple[dict, np.ndarray, np.ndarray]:
    """The ``camera`` label of the scene's camera as it is aimed now, and its ``R``, ``t``."""
    V, angle = _view(scene)
    az, el, _ = scene.aimed
    cam = camera_labels(V, angle, scene.size, az, el)
    return cam, np.array(cam["extrinsics"]["R"]), np.array(cam["extrinsics"]["t"])


def _frame_labels(face, scene, frame, i, resolved_row, reader, requested, R, t,
                  depth) -> dict:
    from facer.render.masks import visible

    names = list(face.landmarks)
    out: dict = {}
    if reader is not None:
        shown = reader.read(resolved_row[None], None if requested is None else requested)[0]
        out["aus"] = reader.as_dict(shown)
    out["head_pose"] = head_pose(face, resolved_row[None], R, t)[0]
    if names:
        P = frame.points[i][[face.landmarks[n] for n in names]]
        xy = scene.project(P)
        vis = visible(scene.vtk_camera, scene.size, P, depth)
        out["landmarks_2d"] = {n: [float(x), float(y), bool(v)]
                               for n, (x, y), v in zip(names, xy, vis)}
    return out


def render_item(sweep: Sweep, item: Item) -> dict[str, bytes]:
    """Render one item: ``{relative path: bytes}`` in writing order (the label last)."""
    from facer.render.masks import mask_png
    from facer.render.scene import parse_camera

    kept, ident = _kept(sweep, item.identity)
    face = kept.face
    size = sweep.size
    scene, masks = _scene(sweep, kept, size)
    scene.set_camera(parse_camera(item.camera))
    cam, R, t = _camera(scene)
    values, aus, extra, clip = _expression(sweep, kept, item.expression)
    reader = _reader(kept)
    label: dict = {"id": item.id, "index": item.index,
                   "spec": {"expression": item.expression, "identity": item.identity,
                            "camera": item.camera},
                   "kind": sweep.kind}
    files: dict[str, bytes] = {}
    res = ident.get("resolution")
    render = {"size": list(size), "aa": sweep.aa, "face_resolution": res,
              "vertices": ident["vertices"], "triangles": ident["triangles"],
              "png_compression": sweep.png_compression}
    if sweep.kind == "still":
        resolved = face.pose_values(values)
        frame = face.evaluate(values)
        image = scene.render(frame)
        cam, R, t = _camera(scene)  # as drawn (a pose's camera render DOFs re-aim it)
        files[f"images/{item.id}.png"] = _png(image, sweep.png_compression)
        ids, depth = _ids_and_depth(sweep, scene, masks, frame)
        if ids is not None:
            files[f"masks/{item.id}.png"] = mask_png(ids)
        requested = None if reader is None else reader.requested(aus)
        per = _frame_labels(face, scene, frame, 0, resolved[0], reader, requested, R, t, depth)
        label.update(image=f"images/{item.id}.png",
                     mask=f"masks/{item.id}.png" if sweep.masks else None)
        label.update(identity=ident, **per, **extra, camera=cam, render=render)
    else:
        files.update(_render_clip(sweep, item, face, scene, masks, values, aus, clip, reader,
                                  label))
        label.update(identity=ident, **extra, camera=cam, render=render)
        label["frames"] = label.pop("frames")  # per-frame labels last
    files[f"labels/{item.id}.json"] = (json.dumps(round_floats(label), separators=(",", ":"))
                                       + "\n").encode("utf-8")
    return files


def _render_clip(sweep, item, face, scene, masks, values, aus, clip, reader,
                 label) -> dict[str, bytes]:
    """The clip's video and masks; per-frame labels go into ``label["frames"]``, each with
    the camera that frame was drawn from (a clip's camera render DOFs move it) and the render
    DOFs the clip moves off their defaults (``render_dofs``)."""
    from facer.render.masks import mask_png
    from facer.render.video import VideoWriter

    fps = sweep.fps
    if clip is not None:
        from facer.player import Player

        player = Player(face, clip, fps=fps)
        times = player.times()
        pose = player.pose_at(times)
        resolved = face.pose_values(pose)
        requested = None
    else:
        n = max(1, int(round(sweep.duration * fps)))
        times = np.arange(n) / fps
        s = np.clip(times / sweep.duration, 0.0, 1.0)
        s = s * s * (3.0 - 2.0 * s)                        # smoothstep: neutral -> the pose
        d = face.dofs.defaults
        raw = d[None] + s[:, None] * (values[0] - d)[None]
        resolved = face.pose_values(raw)
        requested = None if reader is None else s[:, None] * reader.requested(aus)[None]
    frames = face.evaluate(resolved)
    look, _ = render_values(frames)                       # (T, R) as the scene draws them
    moved = [j for j in range(len(RENDER_DOF_NAMES)) if np.any(look[:, j] != _RENDER_DEFAULTS[j])]
    files: dict[str, bytes] = {}
    per_frame = []
    with tempfile.TemporaryDirectory(prefix="facer-batch-") as tmp:
        target = Path(tmp) / f"{item.id}.mp4"
        with VideoWriter(target, sweep.size, fps) as video:
            for i in range(len(frames)):
                video.write(scene.render(frames, i), copy=False)
                ids, depth = _ids_and_depth(sweep, scene, masks, frames, i)
                if ids is not None:
                    files[f"masks/{item.id}/{i:04d}.png"] = mask_png(ids)
                req = None if requested is None else requested[i]
                cam, R, t = _camera(scene)
                per = _frame_labels(face, scene, frames, i, resolved[i], reader, req, R, t,
                                    depth)
                per["camera"] = cam
                if moved:
                    per["render_dofs"] = {RENDER_DOF_NAMES[j]: float(look[i, j]) for j in moved}
                per_frame.append({"frame": i, "t": float(times[i]), **per})
        video_bytes = target.read_bytes()
    out = {f"clips/{item.id}.mp4": video_bytes, **files}
    label.update(video=f"clips/{item.id}.mp4", fps=fps, frame_count=len(per_frame),
                 masks=f"masks/{item.id}/" if sweep.masks else None, frames=per_frame)
    return out


def _png(image: np.ndarray, level: int) -> bytes:
    from PIL import Image

    buf = io.BytesIO()
    Image.fromarray(np.ascontiguousarray(image)).save(buf, format="PNG", compress_level=level)
    return buf.getvalue()


def write_files(out: str | os.PathLike[str], files: dict[str, bytes]) -> None:
    """Write an item's files under ``out``, each atomically, in order (the label last)."""
    from facer.io.atomic import atomic_write_bytes

    root = Path(out)
    for rel, data in files.items():
        atomic_write_bytes(root / rel, data)


def render_chunk(sweep: Sweep, items: list[Item], out: str | None = None) -> list:
    """Render ``items`` in turn: ``[(id, files)]``, or with ``out`` (a folder the worker can
    write) write them and return ``[(id, None)]``."""
    results = []
    for item in items:
        files = render_item(sweep, item)
        if out is not None:
            write_files(out, files)
            results.append((item.id, None))
        else:
            results.append((item.id, files))
    return results


def worker_init() -> None:
    """Process-pool initialiser: Ctrl-C is the client's to handle (it stops the pool)."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)
