"""Labels of a rendered face: AU intensities as shown, camera, head pose, 2-D landmarks.

Numeric only (numpy, scipy); the renderer hands in its camera as matrices.

AU intensities "as the face shows it" (:class:`AUReader`): the AU map says which DOFs each AU
moves, ``values = defaults + G^T a``; after the rig (groups, clamping, the lids following the
gaze) the face shows DOF values ``v``. The intensities read back are

    a* = argmin_{0 <= a <= 1} |G_J^T a - (v_J - defaults_J)|^2 + lam |a - r|^2

over the DOFs ``J`` the map moves, where ``r`` are the intensities asked for (zeros when the
expression was not given as AUs: a clip, a DOF pose) and ``lam`` = 1e-3 only settles AUs the
DOFs cannot tell apart (AU41/43 move the same lid DOF). So an AU asked beyond what its DOFs
allow reads back clamped, and a preset blend reads back as the AUs it put on the face.
The damped system has full column rank, so its unbounded least-squares solution is unique;
when it lies within the bounds (the usual case) it is ``a*``, found with the system's
pseudo-inverse, and a bounded solver (BVLS) runs only when a bound is active.

Camera (OpenCV convention): pixel ``(x, y)`` of world point ``p`` is ``K (R p + t)`` divided
by its third coordinate; camera axes x right, y down, z forward (into the scene);
``K = [[f, 0, cx], [0, f, cy], [0, 0, 1]]`` with ``f = (H / 2) / tan(view_angle / 2)``,
``cx = W / 2 - 1/2``, ``cy = H / 2 - 1/2``: pixel centres are whole numbers, (0, 0) the centre of
the top-left pixel. World units are the face's (centimetres for the built-in face).

Head pose: the head joint's rotation from its bind pose (the identity for faces without a
skeleton), in camera axes: ``R_head = R @ R_joint``, ``t_head = R @ pivot + t``; and as angles
``yaw, pitch, roll`` (degrees; the head's rotation in the camera's view axes, x right, y up,
z toward the camera, is ``Rx(pitch) Ry(yaw) Rz(roll)``, so an orbiting camera's azimuth and
elevation come back exactly as -yaw and pitch; at yaw +-90 pitch and roll are one turn and
roll is given as 0): +yaw turns the face toward the subject's left,
+pitch nods it down, +roll tilts it toward the subject's right, all relative to a head facing
the camera.
"""

from __future__ import annotations

import warnings
from collections.abc import Mapping, Sequence

import numpy as np

__all__ = ["AUReader", "camera_labels", "head_pose", "round_floats", "CV_FROM_VTK"]

#: OpenCV camera axes from VTK eye axes (x right, y up, z toward the viewer).
CV_FROM_VTK = np.diag([1.0, -1.0, -1.0])
LAMBDA = 1e-3
#: How far outside 0..1 the unbounded solution may lie and still be taken (clipped) as the
#: bounded one: a round-off's width (labels keep 4 digits).
INSIDE = 1e-9


class AUReader:
    """Reads AU intensities back from resolved DOF values (see the module docstring).

    ``au_map`` : the face's :class:`~facer.facs.AUMap`; ``dofs`` : its DOFSet.
    """

    def __init__(self, au_map, dofs) -> None:
        self.keys: tuple[str, ...] = tuple(au_map.keys)
        G = au_map.matrix(self.keys, dofs)                     # (A, K)
        self.columns = np.flatnonzero(np.abs(G).sum(axis=0) > 0)
        self._G = G[:, self.columns].T                         # (J, A)
        self._defaults = np.asarray(dofs.defaults, np.float64)[self.columns]
        A = len(self.keys)
        self._lhs = np.vstack([self._G, np.sqrt(LAMBDA) * np.eye(A)])
        # the damped system has full column rank: its least-squares solution is unique, and
        # when it lies in the bounds (the usual case: a pose made of AUs within 0..1) it is
        # the bounded solution too, without the bounded solver's iterations
        self._solve = np.linalg.pinv(self._lhs)                # (A, J + A)
        index = {k: i for i, k in enumerate(self.keys)}
        self._index = index
        # sided pairs whose bilateral key the map does not define: reported as their mean
        self.pairs: list[tuple[str, int, int]] = []
        for k in self.keys:
            if k.endswith("L") and k[:-1] + "R" in index and k[:-1] not in index:
                self.pairs.append((k[:-1], index[k], index[k[:-1] + "R"]))

    def requested(self, aus: Mapping[str, float] | None) -> np.ndarray:
        """(A,) intensities over :attr:`keys` for ``{AU key: intensity}`` (bilateral keys
        the map defines by halves go to both halves; a half of a bilateral key to it)."""
        r = np.zeros(len(self.keys))
        for key, value in (aus or {}).items():
            if key in self._index:
                r[self._index[key]] += value
            elif key + "L" in self._index and key + "R" in self._index:
                r[self._index[key + "L"]] += value
                r[self._index[key + "R"]] += value
            elif key[-1:] in ("L", "R") and key[:-1] in self._index:
                r[self._index[key[:-1]]] += 0.5 * value
        return np.clip(r, 0.0, 1.0)

    def read(self, resolved: np.ndarray, requested: np.ndarray | None = None) -> np.ndarray:
        """``(T, A)`` intensities shown for resolved DOF values ``(T, K)``; ``requested``
        ``(T, A)`` or ``(A,)`` (default zeros)."""
        from scipy.optimize import lsq_linear

        V = np.atleast_2d(np.asarray(resolved, np.float64))
        D = V[:, self.columns] - self._defaults
        A = len(self.keys)
        R = np.zeros((len(V), A)) if requested is None else np.broadcast_to(
            np.asarray(requested, np.float64), (len(V), A))
        out = np.empty((len(V), A))
        done: dict[bytes, int] = {}
        for t in range(len(V)):
            key = D[t].tobytes() + R[t].tobytes()
            if key in done:  # a held pose: the same answer
                out[t] = out[done[key]]
                continue
            rhs = np.concatenate([D[t], np.sqrt(LAMBDA) * R[t]])
            x = self._solve @ rhs
            if x.min() < -INSIDE or x.max() > 1.0 + INSIDE:  # a bound is active
                x = lsq_linear(self._lhs, rhs, bounds=(0.0, 1.0), method="bvls").x
            out[t] = x
            done[key] = t
        return np.clip(out, 0.0, 1.0)

    def as_dict(self, a: np.ndarray, digits: int = 4) -> dict[str, float]:
        """``{AU key: intensity}`` for one frame ``a (A,)``, plus the mean of each sided pair
        under its bilateral key (``AU12`` beside ``AU12L``, ``AU12R``)."""
        out = {k: round(float(v), digits) for k, v in zip(self.keys, a)}
        for key, i, j in self.pairs:
            out[key] = round(float(0.5 * (a[i] + a[j])), digits)
        return out


def camera_labels(view: np.ndarray, view_angle: float, size: Sequence[int],
                  azimuth: float, elevation: float) -> dict:
    """Intrinsics and extrinsics (OpenCV convention) from a VTK view matrix ``(4, 4)``
    (world -> eye), the vertical view angle in degrees and the image size (W, H)."""
    W, H = (int(v) for v in size)
    f = (H / 2.0) / np.tan(np.radians(view_angle) / 2.0)
    K = [[f, 0.0, W / 2.0 - 0.5], [0.0, f, H / 2.0 - 0.5], [0.0, 0.0, 1.0]]
    V = np.asarray(view, np.float64)
    R = CV_FROM_VTK @ V[:3, :3]
    t = CV_FROM_VTK @ V[:3, 3]
    position = -R.T @ t
    return {
        "azimuth": azimuth, "elevation": elevation,
        "intrinsics": {"width": W, "height": H, "fx": f, "fy": f, "cx": W / 2.0 - 0.5,
                       "cy": H / 2.0 - 0.5, "view_angle_deg": float(view_angle), "K": K},
        "extrinsics": {"R": R.tolist(), "t": t.tolist(), "position": position.tolist(),
                       "convention": "opencv: x right, y down, z forward; p_cam = R p + t"},
    }


def head_pose(face, resolved: np.ndarray, R: np.ndarray, t: np.ndarray,
              joint: str = "head") -> list[dict]:
    """Per frame ``{"R", "t", "yaw", "pitch", "roll"}`` of the head in camera axes
    (see the module docstring); ``resolved (T, K)``, camera ``R (3, 3)``, ``t (3,)``."""
    from scipy.spatial.transform import Rotation

    V = np.atleast_2d(resolved)
    sk = face.skeleton
    if sk is not None and joint in sk.names:
        j = sk.names.index(joint)
        angles = face.rig.joint_angles(V, sk.names, base=sk.pose)
        world = sk.forward(angles)[:, j]                          # (T, 4, 4)
        bind = sk.bind_world()[j]
        rel = world[:, :3, :3] @ np.linalg.inv(bind[:3, :3])
        pivot = world[:, :3, 3]
    else:
        rel = np.repeat(np.eye(3)[None], len(V), 0)
        pivot = np.repeat(np.asarray(face.mesh.points, np.float64).mean(axis=0)[None],
                          len(V), 0)
    out = []
    for k in range(len(V)):
        Rh = R @ rel[k]
        th = R @ pivot[k] + t
        q = CV_FROM_VTK @ Rh   # the head in the view's y-up, z-toward-camera axes
        with warnings.catch_warnings():  # yaw +-90: pitch and roll are one turn, roll is 0
            warnings.simplefilter("ignore", UserWarning)
            pitch, yaw, roll = Rotation.from_matrix(q).as_euler("XYZ", degrees=True)
        out.append({"yaw": float(yaw), "pitch": float(pitch), "roll": float(roll),
                    "R": Rh.tolist(), "t": th.tolist()})
    return out


def round_floats(obj, digits: int = 4):
    """``obj`` with every float rounded to ``digits`` (labels: fixed, short text)."""
    if isinstance(obj, float):
        v = round(obj, digits)
        return 0.0 if v == 0 else v
    if isinstance(obj, (np.floating,)):
        return round_floats(float(obj), digits)
    if isinstance(obj, (np.integer,)):
        return int(obj)
    if isinstance(obj, (np.bool_,)):
        return bool(obj)
    if isinstance(obj, Mapping):
        return {k: round_floats(v, digits) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [round_floats(v, digits) for v in obj]
    return obj
