"""Head pose, gaze and head position of face trackers as AU and root-translation channels.

Trackers report the head in *camera space*: OpenFace 2.x ``pose_Rx, pose_Ry, pose_Rz``
(radians, ``R = Rx · Ry · Rz``) and ``pose_Tx, pose_Ty, pose_Tz`` (millimetres), Py-Feat
``Pitch, Yaw, Roll`` (degrees, about the same camera axes, composed the same way). The camera
axes are +x to the image's right, +y down, +z away from the camera, so a subject facing the
camera has facer's axes (+x the subject's left, +y up, +z toward the viewer) as
``S = diag(1, -1, -1)``: a camera rotation ``R`` is ``S R S`` in face space, decomposed as
facer's joints are, ``Rz · Ry · Rx`` (:func:`camera_rotation_to_face`). The face-space angles
(radians) become the head AUs:

=========  =====================================  ===========================================
angle       > 0                                    < 0
=========  =====================================  ===========================================
x (pitch)   AU54 head down                         AU53 head up
y (yaw)     AU51 head turned to the subject's left  AU52 to the subject's right
z (roll)    AU56 head tilted to the subject's right AU55 to the subject's left
=========  =====================================  ===========================================

So in camera terms: ``pose_Rx > 0`` is head down, ``pose_Ry > 0`` is a turn to the subject's
right, ``pose_Rz > 0`` a tilt to the subject's left (Py-Feat's Pitch, Yaw, Roll alike).

Gaze (OpenFace ``gaze_angle_x, gaze_angle_y``, radians, camera space, both eyes averaged):
``gaze_angle_x > 0`` looks to the subject's left (AU61, < 0 AU62), ``gaze_angle_y > 0`` looks
down (AU64, < 0 AU63). The gaze is where the eyes point in the world; an eye joint turns
within the head, so when the head pose is played too the head's yaw and pitch are taken off
(eye yaw = gaze x − head yaw, eye pitch = gaze y − head pitch, small-angle rule); with the pose
left out the gaze is played as it is.

Intensity = angle / full-scale angle: with a character, the angle its AU map gives the AU at
intensity 1 (:func:`full_scale_of`), so the head turns by the captured angle; otherwise
:data:`NOMINAL_FULL_SCALE`.

Head position: off by default (a face drifting in frame is rarely wanted). With
``translation=True`` the position relative to the first usable row drives the root joint's
translation DOFs ``<root>.tx|ty|tz`` (x = Tx, y = −Ty, z = −Tz, times ``translation_scale``
character units per millimetre, default 0.1: centimetres). Without it, the distance to the
camera alone, relative to its median, becomes AU57 (head forward, toward the camera) and AU58
(back), full scale :data:`FORWARD_FULL_SCALE_MM`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np

__all__ = ["NOMINAL_FULL_SCALE", "FORWARD_FULL_SCALE_MM", "camera_rotation_to_face",
           "head_aus", "gaze_aus", "forward_aus", "translation_dofs", "full_scale_of"]

#: Full-scale angles (radians) of the head and eye AUs when no character gives its own:
#: head yaw 45°, pitch and roll 30°, eyes 30° sideways and 25° up or down.
NOMINAL_FULL_SCALE = {51: math.radians(45), 52: math.radians(45), 53: math.radians(30),
                      54: math.radians(30), 55: math.radians(30), 56: math.radians(30),
                      61: math.radians(30), 62: math.radians(30), 63: math.radians(25),
                      64: math.radians(25)}
#: Millimetres toward (AU57) or away from (AU58) the camera at intensity 1.
FORWARD_FULL_SCALE_MM = 30.0

_S = np.diag([1.0, -1.0, -1.0])


def camera_rotation_to_face(angles: np.ndarray) -> np.ndarray:
    """Camera-space ``(rx, ry, rz)`` radians, ``R = Rx · Ry · Rz`` -> face-space ``(x, y, z)``
    radians with ``R' = S R S = Rz(z) · Ry(y) · Rx(x)`` (facer's joint order).

    angles : (T, 3). Returns (T, 3).
    """
    from scipy.spatial.transform import Rotation

    a = np.asarray(angles, dtype=np.float64).reshape(-1, 3)
    r = Rotation.from_euler("XYZ", a).as_matrix()          # intrinsic: Rx · Ry · Rz
    face = _S @ r @ _S
    zyx = Rotation.from_matrix(face).as_euler("ZYX")         # intrinsic: Rz · Ry · Rx
    return zyx[:, ::-1].copy()


def _split(values: np.ndarray, pos: int, neg: int, scale: Mapping[int, float]):
    return (np.maximum(values, 0.0) / scale[pos], np.maximum(-values, 0.0) / scale[neg])


def head_aus(face_angles: np.ndarray, scale: Mapping[int, float]) -> dict[str, np.ndarray]:
    """``{AU key: (T,) intensity}`` of the head AUs 51-56 from face-space angles (T, 3)."""
    out = {}
    for axis, pos, neg in ((0, 54, 53), (1, 51, 52), (2, 56, 55)):
        out[f"AU{pos}"], out[f"AU{neg}"] = _split(face_angles[:, axis], pos, neg, scale)
    return out


def gaze_aus(gaze_x: np.ndarray, gaze_y: np.ndarray, scale: Mapping[int, float],
             head: np.ndarray | None = None) -> dict[str, np.ndarray]:
    """``{AU key: (T,) intensity}`` of the eye AUs 61-64 from OpenFace gaze angles (T,);
    ``head`` (T, 3) face-space head angles to take off (see the module docstring)."""
    yaw = np.asarray(gaze_x, dtype=np.float64)
    pitch = np.asarray(gaze_y, dtype=np.float64)
    if head is not None:
        yaw = yaw - head[:, 1]
        pitch = pitch - head[:, 0]
    out = {}
    out["AU61"], out["AU62"] = _split(yaw, 61, 62, scale)
    out["AU64"], out["AU63"] = _split(pitch, 64, 63, scale)
    return out


def forward_aus(tz_mm: np.ndarray, good: np.ndarray) -> dict[str, np.ndarray]:
    """AU57 (toward the camera) and AU58 (away) from the camera distance ``pose_Tz`` (T,),
    relative to its median over the usable rows ``good`` (T,) bool."""
    ref = float(np.median(tz_mm[good])) if good.any() else 0.0
    toward = ref - np.asarray(tz_mm, dtype=np.float64)
    return {"AU57": np.maximum(toward, 0.0) / FORWARD_FULL_SCALE_MM,
            "AU58": np.maximum(-toward, 0.0) / FORWARD_FULL_SCALE_MM}


def translation_dofs(t_mm: np.ndarray, good: np.ndarray, root: str,
                     scale: float = 0.1) -> dict[str, np.ndarray]:
    """``{"<root>.tx": (T,), ...}``: camera-space positions (T, 3) mm relative to the first
    usable row, in face space, times ``scale`` character units per millimetre."""
    t = np.asarray(t_mm, dtype=np.float64).reshape(-1, 3)
    first = int(np.flatnonzero(good)[0]) if good.any() else 0
    d = (t - t[first]) @ _S * scale
    return {f"{root}.{axis}": d[:, k] for k, axis in enumerate(("tx", "ty", "tz"))}


def full_scale_of(character) -> dict[int, float]:
    """{head or eye AU: radians at intensity 1} from a character's AU map.

    For each joint the AU turns, its gain plus the gains of its ancestors the AU also turns
    (a head turn shared by neck and head is their sum); the AU's full scale is the largest of
    these (two eyes turn side by side, each by its own gain). AUs the map lacks, or that turn
    no joint, are left out.
    """
    out: dict[int, float] = {}
    au_map = character.au_map
    skeleton = character.skeleton
    if au_map is None or skeleton is None:
        return out
    bindings = character.rig.joint_bindings
    index = {name: i for i, name in enumerate(skeleton.names)}
    for number in NOMINAL_FULL_SCALE:
        key = f"AU{number}"
        if key not in au_map:
            continue
        per_joint: dict[int, float] = {}
        for dof, gain in au_map.gains(key).items():
            b = bindings.get(dof)
            if b is not None and b[1] < 3 and b[0] in index:
                per_joint[index[b[0]]] = per_joint.get(index[b[0]], 0.0) + abs(gain)
        best = 0.0
        for j, g in per_joint.items():
            total, p = g, int(skeleton.parents[j])
            while p >= 0:
                total += per_joint.get(p, 0.0)
                p = int(skeleton.parents[p])
            best = max(best, total)
        if best > 0:
            out[number] = best
    return out
