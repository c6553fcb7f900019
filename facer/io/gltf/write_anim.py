"""Writing facer animations as glTF animations, for :func:`facer.io.gltf.write.write_glb`.

A :class:`~facer.clip.Clip` is sampled at its fps (or the export's) through the whole rig on
one time base: ``weights`` of the mesh node are the effective weights of every written target,
joint rotations are unit quaternions made continuous, joints whose translation DOFs move get
``translation`` keys (the offset plus the translation, in metres); all ``LINEAR``. A
:class:`~facer.io.gltf.animation.WeightsAnimation` of morph targets on a face with no
in-betweens or correctives is written exactly (:func:`~facer.io.gltf.animation.sampler_curves`);
any other becomes a clip first.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable, Mapping
from pathlib import Path

import numpy as np

from facer.errors import FacerError, UnknownNameError
from facer.io.gltf.animation import WeightsAnimation, clip_times, sampler_curves
from facer.io.gltf.container import METRES_PER_UNIT, GltfWarning

__all__ = ["AnimationWriter", "quaternions"]

def quaternions(angles: np.ndarray) -> np.ndarray:
    """(T, 3) Euler angles (x, y, z), L = Rz Ry Rx -> (T, 4) unit quaternions (x, y, z, w),
    signs chosen so consecutive keys have a non-negative dot product (no flips)."""
    from scipy.spatial.transform import Rotation

    q = Rotation.from_euler("ZYX", np.asarray(angles)[:, ::-1]).as_quat()
    if len(q) > 1:
        dots = np.einsum("ij,ij->i", q[1:], q[:-1])
        flips = np.concatenate([[1.0], np.cumprod(np.where(dots < 0, -1.0, 1.0))])
        q = q * flips[:, None]
    return q


def _add_channel(samplers: list, channels: list, inp: int, out: int, node: int, path: str,
                 interpolation: str = "LINEAR") -> None:
    """Append a sampler (accessors ``inp`` times, ``out`` values) and the channel driving
    ``path`` of ``node`` with it."""
    samplers.append({"input": inp, "output": out, "interpolation": interpolation})
    channels.append({"sampler": len(samplers) - 1, "target": {"node": node, "path": path}})


class AnimationWriter:
    """The glTF animations of one export, their accessors added to its buffer builder ``b``.

    written : the activation columns of the targets the mesh has, in target order;
    rest_act : (1, C) activations at the rest pose; rest_angles : (J, 3) the joints' rest
    angles (None without a skeleton); first_joint : node index of joint 0;
    fps : sampling rate over the clips' own; progress : called with the frames sampled so far.
    ``animations`` collects the glTF animation objects, ``summary`` {name, frames, channels}.
    """

    def __init__(self, b, character, written: list[int], rest_act: np.ndarray,
                 rest_angles: np.ndarray | None, first_joint: int, fps: float | None,
                 progress: Callable[[int], None] | None, path: Path) -> None:
        self.b, self.character = b, character
        self.morphs, self.skeleton = character.morphs, character.skeleton
        self.written, self.rest_act, self.rest_angles = written, rest_act, rest_angles
        self.first_joint, self.fps, self.progress, self.path = first_joint, fps, progress, path
        self.has_shapes = bool(self.morphs.inbetweens or self.morphs.combinations)
        self.animations: list[dict] = []
        self.summary: list[dict] = []
        self.done = 0

    def add(self, anim) -> None:
        """Write ``anim``: a clip, or a WeightsAnimation (exact, else as a clip)."""
        from facer.clip import Clip

        if isinstance(anim, Mapping):
            raise FacerError("glTF export: pass animations as a list (clips or "
                             "WeightsAnimation), or a mapping of name -> channels as the whole "
                             "argument")
        morphs = self.morphs
        exact = (isinstance(anim, WeightsAnimation) and not self.has_shapes
                 and all(k in morphs.names for k in anim.channels))
        if isinstance(anim, WeightsAnimation) and not exact:
            unknown = [k for k in anim.channels if k not in self.character.dofs]
            if unknown:
                raise UnknownNameError("morph target", unknown, self.character.dofs.names,
                                       f"animation {anim.name!r}")
            anim = anim.to_clip(self.fps or 30.0)
        if exact:
            self._exact(anim)
            return
        if not isinstance(anim, Clip):
            raise FacerError(f"glTF export: expected clips or WeightsAnimation objects, got "
                             f"{type(anim).__name__}")
        self._sampled(anim)

    def _exact(self, anim: WeightsAnimation) -> None:
        """``anim``'s curves as one weights sampler on the union of their key times (targets
        it does not animate hold their rest weight); nothing when the mesh has no targets."""
        from facer.channel import Channel

        b, morphs = self.b, self.morphs
        if not self.written:
            return
        rest = dict(zip(morphs.names, self.rest_act[0]))
        chans = [anim.channels.get(morphs.names[c]) or
                 Channel((), default=float(rest[morphs.names[c]]), name=morphs.names[c])
                 for c in self.written]
        interp, times, output = sampler_curves(chans, self.fps or 60.0, anim.name)
        inp = b.accessor(times.astype(np.float32).reshape(-1, 1), "SCALAR", 5126, bounds=True)
        out = b.accessor(output.astype(np.float32).reshape(-1, 1), "SCALAR", 5126)
        samplers, channels = [], []
        _add_channel(samplers, channels, inp, out, 0, "weights", interp)
        self.animations.append({"name": anim.name, "samplers": samplers, "channels": channels})
        self.summary.append({"name": anim.name, "frames": int(len(times)), "channels": 1})

    def _sampled(self, clip) -> None:
        """``clip`` sampled through the rig: one time base, the weights of the written
        targets and the channels of the joints that move (:meth:`_joint_channels`). A clip
        that moves nothing is not written (a warning says so)."""
        b, character, morphs = self.b, self.character, self.morphs
        times = clip_times(clip, self.fps)
        pose = clip.evaluate(times, character)
        resolved = character.pose_values(pose)
        samplers, channels = [], []
        inp = b.accessor(times.astype(np.float32).reshape(-1, 1), "SCALAR", 5126, bounds=True)
        if self.written:
            act = morphs.activations(character.rig.morph_weights(resolved, morphs.names))
            out = b.accessor(act[:, self.written].astype(np.float32).reshape(-1, 1), "SCALAR",
                             5126)
            _add_channel(samplers, channels, inp, out, 0, "weights")
        if self.skeleton is not None:
            self._joint_channels(inp, resolved, samplers, channels)
        self.done += len(times)
        if self.progress is not None:
            self.progress(self.done)
        name = clip.name or f"clip{len(self.animations)}"
        if channels:
            self.animations.append({"name": name, "samplers": samplers, "channels": channels})
        else:
            b.accessors.pop()  # the unused input
            b.views.pop()
            # stacklevel: the caller of write_glb
            warnings.warn(f"{self.path}: clip {name!r} moves nothing on this face; no "
                          "animation written", GltfWarning, stacklevel=4)
        self.summary.append({"name": name, "frames": int(len(times)), "channels": len(channels)})

    def _joint_channels(self, inp: int, resolved: np.ndarray, samplers: list,
                        channels: list) -> None:
        """Rotation keys (T, 4) of every joint whose angles leave the rest pose, translation
        keys (T, 3) (offset plus translation DOFs, metres) of every joint they move;
        ``resolved``: (T, D) DOF values."""
        b, rig, skeleton = self.b, self.character.rig, self.skeleton
        angles = rig.joint_angles(resolved, skeleton.names, base=skeleton.pose)
        moves = rig.joint_translations(resolved, skeleton.names)
        for j in range(len(skeleton)):
            node = self.first_joint + j
            if not np.array_equal(angles[:, j],
                                  np.broadcast_to(self.rest_angles[j], angles[:, j].shape)):
                q = quaternions(angles[:, j]).astype(np.float32)
                q /= np.linalg.norm(q, axis=1, keepdims=True)
                _add_channel(samplers, channels, inp, b.accessor(q, "VEC4", 5126), node,
                             "rotation")
            if moves is not None and np.any(moves[:, j]):
                # the node's translation: the joint offset plus the translation DOFs
                v = ((skeleton.offsets[j] + moves[:, j]) * METRES_PER_UNIT).astype(np.float32)
                _add_channel(samplers, channels, inp, b.accessor(v, "VEC3", 5126), node,
                             "translation")
