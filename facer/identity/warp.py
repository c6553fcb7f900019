"""The identity warp: a smooth space warp of a built face, defined from its landmarks.

``W : R^3 -> R^3`` is built once per (face, identity) and applied to every point the face has
(rest points, morph shapes, joints), so everything that coincides at rest keeps coinciding and
non-intersecting surfaces stay apart (the warp is a diffeomorphism for parameters in range:
its Jacobian determinant stays positive, a test checks). In layers::

    W(p) = A(p + D(p))                      D: regional displacements; A: the head's scale
    W'(p) = W(p) + b_e(p) (S_e(p) - W(p))    near each eye e: its similarity S_e
    W''(p) = N(F(W'(p)))                     F: the lids' folds; N: the neck

* Regional terms (``D``): each is a smooth anisotropic falloff ``f(p) = (1 - |q|^2 / 6)^3``,
  ``q = (p - c) / r``, zero for ``|q| >= sqrt 6`` (compact and twice differentiable, close to
  the Gaussian ``exp(-|q|^2 / 2)``), around a landmark-derived centre ``c`` with radii ``r``
  (3,), times either a translation ``v`` (3,) or a scaling ``diag(k) (p - q)`` about a pivot ``q``
  (lips' fullness and width scale about the stomion, so the closed mouth stays closed).
  Centres, radii and displacements are scaled by the face's eye spacing over 6.2 cm, so a
  re-sculpted face keeps its regions. Sex, age and adiposity act through the same terms
  (:func:`effective`).
* ``A``: ``c + diag(sx, sy, sz) (p - c)`` about the eye line (head width, height).
* Eyes: each eyeball must stay a sphere (it turns about its joint under the lids), so within
  ``1.15`` eyeball radii of its centre the warp is the similarity
  ``S_e(p) = W(c_e) + s_e R_z(±tilt) (p - c_e)`` (``s_e`` the cube root of ``det J_W(c_e)``
  times the eye-size factor), blended into ``W`` by a quintic smoothstep out to ``2.6`` radii.

* Folds (``lid_fold``): about each warped eye, translations of the skin between the crease
  and the brow (down and forward: hooded) and over the inner canthus (an epicanthic fold),
  each falloff times a smoothstep of the distance from the eye's centre (0 within 1.22
  eyeball radii): the eyeball and the lid on it keep their similarity.
* Neck (``neck_width``, ``neck_length``): below the jaw, ``x, z`` scaled about the neck's
  axis by ``1 + k h(y)`` and ``y`` lowered by ``L g(y)`` (smoothsteps from the top of the neck).

Normals go through the Jacobian: ``n' = cof(J) n / |cof(J) n|`` with ``J`` analytic (each
term's gradient, the smoothstep's gradient). Numeric only (numpy).
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from facer.identity.params import Identity

__all__ = ["IdentityWarp", "effective", "age_share"]

_DIAG = np.arange(3)
#: the falloff (1 - |q|^2 / 6)^3 (|q| < sqrt 6) is a compact, C2 stand-in for exp(-|q|^2 / 2)
_SUPPORT2 = 6.0
_SUPPORT = float(np.sqrt(_SUPPORT2))



def age_share(age: float) -> tuple[float, float]:
    """``(old, young)``: 0..1 shares of ageing past 30 (at 85: 1) and of youth under 30 (at 18:
    1)."""
    return float(np.clip((age - 30.0) / 55.0, 0.0, 1.0)), float(np.clip((30.0 - age) / 12.0,
                                                                          0.0, 1.0))


#: The upper lid's fold, per unit of ``lid_fold`` (+1 hooded): (centre offset from the eye's
#: centre, radii, displacement), cm on the built face (mirrored for the right eye): the skin
#: between the lid's crease and the brow comes down and forward over the crease (the outer
#: half most), and the skin over the inner canthus down and toward the eye (an epicanthic
#: fold). Each is gated by the distance from the eye's centre (0 within 1.22 eyeball radii,
#: full from 1.6): the lid on the eyeball and the eyeball itself do not move.
_FOLD = (
    ((0.35, 1.0, 0.95), (1.15, 0.45, 0.75), (0.0, -0.27, 0.13)),
    ((-1.25, 0.2, 1.2), (0.35, 0.4, 0.5), (0.12, -0.08, 0.05)),
)
_FOLD_GATE = (1.22, 1.6)

_OFFSETS = ("brow_ridge", "forehead_slope", "cheekbones", "jaw_width", "jaw_angle", "chin",
            "nose_length", "nose_width", "nose_bridge", "nose_tip", "lip_fullness", "lip_width",
            "eye_size", "lid_fold", "neck_width", "neck_length", "brow_lift", "brow_fine",
            "lower_face")


def effective(identity: Identity) -> dict[str, float]:
    """Regional amounts after sex, age and adiposity are folded in (what the terms use), each
    clipped to -1.5..1.5 (so the warp stays a diffeomorphism at every corner of the space)."""
    v = identity.values
    sex, adip = v["sex"], v["adiposity"]
    old, young = age_share(v["age"])
    e = dict(v)
    e["brow_ridge"] = v["brow_ridge"] - 1.1 * sex
    e["forehead_slope"] = v["forehead_slope"] - 0.8 * sex
    e["cheekbones"] = v["cheekbones"] + 0.5 * sex - 0.3 * old - 0.3 * adip
    e["jaw_width"] = v["jaw_width"] - 1.1 * sex + 0.4 * adip
    e["jaw_angle"] = v["jaw_angle"] - 0.9 * sex
    e["chin"] = v["chin"] - 0.75 * sex
    e["nose_length"] = v["nose_length"] - 0.6 * sex + 0.35 * old
    e["nose_width"] = v["nose_width"] - 0.6 * sex + 0.3 * adip + 0.2 * old
    e["nose_bridge"] = v["nose_bridge"] - 0.4 * sex
    e["nose_tip"] = v["nose_tip"] + 0.25 * sex - 0.35 * old
    e["lip_fullness"] = v["lip_fullness"] + 0.75 * sex - 0.8 * old + 0.2 * young + 0.2 * adip
    e["lip_width"] = v["lip_width"] + 0.1 * adip - 0.1 * sex
    e["eye_size"] = v["eye_size"] + 0.6 * sex - 0.25 * adip
    e["head_width"] = v["head_width"] * (1.0 - 0.045 * sex + 0.04 * adip)
    e["head_height"] = v["head_height"] * (1.0 - 0.03 * sex)
    # feminine brows sit higher and are finer; masculine ones lower and heavier
    e["brow_lift"] = 0.9 * sex
    e["brow_fine"] = 0.9 * max(sex, 0.0)     # and arched (masculine ones keep their shape)
    # a feminine lower face tapers from the cheekbones to the chin: the cheeks beside and below
    # the mouth come in (masculine faces are broad there through jaw_width already)
    e["lower_face"] = 0.8 * max(sex, 0.0)
    e["lid_fold"] = v["lid_fold"] + 0.4 * old + 0.15 * adip
    e["neck_width"] = v["neck_width"] - 0.6 * sex + 0.5 * adip + 0.15 * old
    e["neck_length"] = v["neck_length"] + 0.3 * sex - 0.25 * adip - 0.2 * old
    for name in _OFFSETS:
        e[name] = float(np.clip(e[name], -1.5, 1.5))
    e["old"], e["young"] = old, young
    return e


class IdentityWarp:
    """The warp of one identity over one face (see the module docstring).

    landmarks : {name: (3,) position}; eye_centres : {"L"|"R": ((3,) centre, radius)}
    """

    def __init__(self, identity: Identity, landmarks: Mapping[str, np.ndarray],
                 eye_centres: Mapping[str, tuple[np.ndarray, float]]) -> None:
        self.identity = identity
        self.lm = {k: np.asarray(v, float) for k, v in landmarks.items()}
        self.eyes = dict(eye_centres)
        e = self.e = effective(identity)
        lm = self.lm
        if "eye_L" in lm and "eye_R" in lm:
            self.unit = float(abs(lm["eye_L"][0] - lm["eye_R"][0]) / 6.2)
        else:
            self.unit = 1.0
        u = self.unit
        self._c, self._r, self._v = [], [], []           # translations
        self._sc, self._sr, self._sq, self._sk = [], [], [], []   # scalings about a pivot

        def has(*names):
            return all(n in lm for n in names)

        def move(c, r, v, amount):
            if amount != 0.0:
                self._c.append(np.asarray(c, float))
                self._r.append(np.asarray(r, float) * u)
                self._v.append(np.asarray(v, float) * u * amount)

        def scale(c, r, q, k, amount):
            if amount != 0.0:
                self._sc.append(np.asarray(c, float))
                self._sr.append(np.asarray(r, float) * u)
                self._sq.append(np.asarray(q, float))
                self._sk.append(np.asarray(k, float) * amount)

        off = lambda p, d: p + np.asarray(d, float) * u  # noqa: E731
        sides = (("L", 1.0), ("R", -1.0))
        old, adip = e["old"], e["adiposity"]
        for s, sx in sides:
            if has(f"brow_mid_{s}"):
                bm = lm[f"brow_mid_{s}"]
                move(off(bm, (0.3 * sx, 0.1, 0)), (1.5, 0.8, 1.3), (0, 0.16, 0), e["brow_lift"])
                scale(bm, (1.7, 0.55, 1.3), bm, (0, -0.3, 0), e["brow_lift"])
                if has(f"brow_inner_{s}", f"brow_outer_{s}"):
                    # feminine brows finer from head to tail and arched (the peak two thirds
                    # of the way out, the tail lower)
                    bi, bo = lm[f"brow_inner_{s}"], lm[f"brow_outer_{s}"]
                    peak = bm + 0.55 * (bo - bm)
                    for q in (bi + 0.35 * (bm - bi), peak):
                        scale(q, (0.9, 0.55, 1.3), q, (0, -0.4, 0), e["brow_fine"])
                    move(off(peak, (0, 0.1, 0)), (0.8, 0.6, 1.2), (0, 0.18, 0), e["brow_fine"])
                    move(bo, (0.6, 0.5, 1.2), (0, -0.06, 0), e["brow_fine"])
                move(off(lm[f"brow_mid_{s}"], (0, 0.1, -0.3)), (1.6, 0.7, 1.4), (0, 0.05, 0.45),
                     e["brow_ridge"])
            if has(f"cheekbone_{s}"):
                cb = lm[f"cheekbone_{s}"]
                move(cb, (1.5, 1.1, 1.6), (0.45 * sx, 0.12, 0.3), e["cheekbones"])
                move(off(cb, (0.2 * sx, -2.2, -1.0)), (1.9, 1.9, 2.3), (0.7 * sx, -0.1, 0.35),
                     adip)
                move(off(cb, (-0.2 * sx, -1.8, -0.3)), (1.6, 1.4, 1.8), (0, -0.25, 0), old)
            if has(f"jaw_angle_{s}"):
                ja = lm[f"jaw_angle_{s}"]
                move(off(ja, (0, 0, 2.0)), (2.2, 2.2, 3.5), (0.7 * sx, 0, 0), e["jaw_width"])
                move(ja, (1.8, 1.6, 2.2), (0.25 * sx, -0.5, -0.15), e["jaw_angle"])
            if has(f"nose_wing_{s}"):
                move(lm[f"nose_wing_{s}"], (0.8, 0.8, 1.0), (0.35 * sx, 0, 0), e["nose_width"])
            if has(f"lip_corner_{s}"):
                lc = lm[f"lip_corner_{s}"]
                jowl = np.array([lc[0] * 1.8, lc[1] - 1.4 * u, lc[2] - 2.5 * u])
                move(jowl, (1.6, 1.4, 2.0), (0.12 * sx, -0.35, 0), old)
                move(off(jowl, (0.4 * sx, -0.3, -1.8)), (2.0, 1.6, 2.5), (0.6 * sx, -0.2, 0.2),
                     adip)
                move(off(jowl, (0.5 * sx, 0.4, -1.6)), (2.2, 2.0, 2.6), (-0.6 * sx, 0, 0),
                     e["lower_face"])
            if has(f"brow_outer_{s}"):
                move(lm[f"brow_outer_{s}"], (1.2, 0.8, 1.5), (0, -0.18, 0), old)
            if has(f"lid_lower_{s}"):
                move(off(lm[f"lid_lower_{s}"], (0, -0.55, -0.1)), (0.9, 0.35, 0.7),
                     (0, -0.05, 0.13), old)
            if s in self.eyes:
                move(self.eyes[s][0], (2.6, 2.2, 2.6), (0.35 * sx, 0, 0), e["eye_spacing"])
            ears = [v for k, v in lm.items() if k.startswith("ear") and k.endswith(f"_{s}")]
            if ears:
                ec = np.mean(ears, axis=0)
                scale(ec, (1.5, 2.5, 1.5), ec, (0.15, 0.15, 0.15), e["ear_size"])
                move(off(ec, (0, 0, -0.5)), (1.2, 2.5, 1.5), (0.35 * sx, 0, 0),
                     e["ear_protrusion"])
        if has("brow_inner_L", "brow_inner_R"):
            glabella = (lm["brow_inner_L"] + lm["brow_inner_R"]) / 2
            move(glabella, (1.0, 0.7, 1.2), (0, 0, 0.4), e["brow_ridge"])
            move(off(glabella, (0, 4.5, -1.5)), (5.0, 3.0, 3.5), (0, -0.1, -0.55),
                 e["forehead_slope"])
            if has("nose_tip"):
                bridge = glabella + 0.45 * (lm["nose_tip"] - glabella)
                move(bridge, (0.7, 1.3, 1.2), (0, 0, 0.25), e["nose_bridge"])
        if has("chin"):
            move(off(lm["chin"], (0, -0.3, -0.5)), (1.6, 1.3, 1.6), (0, -0.35, 0.55), e["chin"])
            move(off(lm["chin"], (0, -1.6, -2.5)), (2.5, 1.2, 2.5), (0, -0.35, -0.1), old)
            move(off(lm["chin"], (0, -2.0, -3.0)), (2.8, 1.4, 2.6), (0, -0.8, 0.4), adip)
        if has("nose_tip"):
            move(lm["nose_tip"], (1.3, 1.3, 1.6), (0, -0.45, 0.22), e["nose_length"])
            move(lm["nose_tip"], (0.7, 0.7, 0.9), (0, 0.12, 0.18), e["nose_tip"])
        if has("stomion_upper"):
            st = lm["stomion_upper"]
            scale(st, (1.5, 0.9, 1.0), st, (0, 0.35, 0), e["lip_fullness"])
            move(st, (1.5, 0.9, 1.0), (0, 0, 0.18), e["lip_fullness"])
            scale(st, (2.6, 1.3, 1.6), st, (0.10, 0, 0), e["lip_width"])
            if has("lip_upper"):
                for sx in (1.0, -1.0):   # the bow's peaks: the vermilion border beside the philtrum
                    peak = off(lm["lip_upper"], (0.42 * sx, 0.12, -0.05))
                    move(peak, (0.3, 0.25, 0.5), (0, 0.09, 0.03), e["cupid_bow"])
        a = e["asymmetry"]
        if has("brow_mid_L"):
            move(lm["brow_mid_L"], (1.5, 1.0, 1.5), (0, 0.12, 0), a)
        if "L" in self.eyes:
            move(self.eyes["L"][0], (1.6, 1.4, 2.0), (0, 0.07, 0), a)
        if has("lip_corner_L"):
            move(lm["lip_corner_L"], (0.9, 0.8, 1.2), (0, 0.07, 0), a)
        if has("nose_tip"):
            move(lm["nose_tip"], (0.8, 1.0, 1.2), (0.1, 0, 0), a)
        if has("chin"):
            move(lm["chin"], (2.0, 1.5, 2.0), (0.12, 0, 0), a)

        def stack(rows, width=3):
            return np.array(rows, float).reshape(-1, width)

        self._c, self._ir, self._v = stack(self._c), 1.0 / stack(self._r), stack(self._v)
        self._sc, self._sir = stack(self._sc), 1.0 / stack(self._sr)
        self._sq, self._sk = stack(self._sq), stack(self._sk)
        y0 = float(np.mean([lm[k][1] for k in ("eye_L", "eye_R") if k in lm] or [0.0]))
        self._centre = np.array([0.0, y0, 0.0])
        sx, sy = e["head_width"], e["head_height"]
        self._scale = np.array([sx, sy, 0.5 * (sx + sy)])
        # the eyes' similarities, from the warp without them
        self._eye = []
        for s, sign in sides:
            if s not in self.eyes:
                continue
            c, radius = self.eyes[s]
            c = np.asarray(c, float)
            J = self._plain(c[None], jac=True)[1][0]
            k = np.cbrt(max(np.linalg.det(J), 1e-6)) * (1.0 + 0.10 * e["eye_size"])
            th = sign * 0.14 * e["eye_tilt"]
            R = np.array([[np.cos(th), -np.sin(th), 0], [np.sin(th), np.cos(th), 0], [0, 0, 1]])
            self._eye.append((c, self._plain(c[None])[0], k * R, 1.15 * radius, 2.6 * radius))
        # the neck (below the jaw), in the warped face: its width and length
        self._neck = None
        if e["neck_width"] != 0.0 or e["neck_length"] != 0.0:
            cy, (_, sy, sz) = self._centre[1], self._scale
            y_top = cy + sy * (-10.0 * u - cy)      # under the jaw (the built face's -10 cm)
            self._neck = ((0.12 * e["neck_width"], 0.08 * e["neck_width"]),
                          1.2 * u * e["neck_length"], -0.8 * u * sz, y_top,
                          y_top - 4.0 * u * sy, y_top - 6.0 * u * sy)
        # the upper lids' fold, about each warped eye (its scale; the eyeball stays put)
        self._folds = []
        for (s, sign), (c, wc, M, r0, _) in zip([x for x in sides if x[0] in self.eyes],
                                                 self._eye):
            amount = e["lid_fold"]
            if amount == 0.0:
                continue
            kk = float(np.cbrt(np.linalg.det(M)))
            radius = r0 / 1.15
            for offset, radii, v in _FOLD:
                off = np.array(offset) * (sign, 1.0, 1.0)
                vv = np.array(v) * (sign, 1.0, 1.0)
                self._folds.append((wc + kk * off, 1.0 / (kk * np.array(radii)),
                                    kk * amount * vv, wc, kk * _FOLD_GATE[0] * radius,
                                    kk * _FOLD_GATE[1] * radius))

    def numeric_jacobian(self, points: np.ndarray, h: float = 1e-4) -> np.ndarray:
        """(N, 3, 3) Jacobian by central differences (a check of :meth:`jacobian`)."""
        p = np.asarray(points, dtype=np.float64).reshape(-1, 3)
        J = np.empty((len(p), 3, 3))
        for j in range(3):
            e = np.zeros(3)
            e[j] = h
            J[:, :, j] = (self(p + e) - self(p - e)) / (2 * h)
        return J

    # -- evaluation ---------------------------------------------------------------------
    def _plain(self, p: np.ndarray, jac: bool = False):
        """W without the eyes' similarities at ``p`` (N, 3): ``w`` (N, 3), and with ``jac``
        also its Jacobian (N, 3, 3). Each term is evaluated only within its support: the
        points are sorted by x once and each term reads the slice its x range spans."""
        order = np.argsort(p[:, 0], kind="stable")
        ps = p[order]
        xs = ps[:, 0]
        d = np.zeros_like(ps)
        J = np.zeros((len(p), 3, 3)) if jac else None
        terms = [(c, ir, v, None, None) for c, ir, v in zip(self._c, self._ir, self._v)]
        terms += [(c, ir, None, q0, k) for c, ir, q0, k in
                  zip(self._sc, self._sir, self._sq, self._sk)]
        for c, ir, v, q0, k in terms:
            lo, hi = np.searchsorted(xs, [c[0] - _SUPPORT / ir[0], c[0] + _SUPPORT / ir[0]])
            if hi <= lo:
                continue
            q = (ps[lo:hi] - c) * ir
            r2 = np.einsum("ij,ij->i", q, q)
            near = np.flatnonzero(r2 < _SUPPORT2)
            if not len(near):
                continue
            rows = lo + near
            qn = q[near]
            a = 1.0 - r2[near] / _SUPPORT2
            f = a * a * a                                                    # (m,)
            if v is not None:
                d[rows] += f[:, None] * v
            else:
                sdisp = (ps[rows] - q0) * k                                  # (m, 3)
                d[rows] += f[:, None] * sdisp
            if jac:
                grad = qn * ((-6.0 / _SUPPORT2) * a * a)[:, None] * ir       # (m, 3) df/dp
                if v is not None:
                    J[rows] += v[None, :, None] * grad[:, None, :]
                else:
                    J[rows] += sdisp[:, :, None] * grad[:, None, :]
                    J[rows[:, None], _DIAG, _DIAG] += f[:, None] * k
        back = np.empty_like(d)
        back[order] = d
        w = self._centre + self._scale * (p + back - self._centre)
        if not jac:
            return w
        Jb = np.empty_like(J)
        Jb[order] = J
        Jb[:, _DIAG, _DIAG] += 1.0
        Jb *= self._scale[None, :, None]
        return w, Jb

    def _warp(self, p: np.ndarray, jac: bool = False):
        out = self._plain(p, jac)
        w, J = out if jac else (out, None)
        for c, wc, M, r0, r1 in self._eye:
            rel = p - c
            dist = np.linalg.norm(rel, axis=1)
            near = np.flatnonzero(dist < r1)
            if not len(near):
                continue
            t = np.clip((r1 - dist[near]) / (r1 - r0), 0.0, 1.0)
            b = t * t * t * (t * (6.0 * t - 15.0) + 10.0)                   # quintic smoothstep
            sim = wc + rel[near] @ M.T
            gap = sim - w[near]
            if jac:
                db = 30.0 * t * t * (t - 1.0) ** 2 / (r1 - r0)               # d b / d(-dist)
                grad_b = -db[:, None] * rel[near] / np.maximum(dist[near], 1e-12)[:, None]
                J[near] += (b[:, None, None] * (M[None] - J[near])
                            + gap[:, :, None] * grad_b[:, None, :])
            w[near] += b[:, None] * gap
        for c, ir, v, centre, ra, rb in self._folds:
            near = np.flatnonzero(np.abs(w[:, 0] - c[0]) < _SUPPORT / ir[0])
            qn = (w[near] - c) * ir
            r2 = np.einsum("ij,ij->i", qn, qn)
            inside = r2 < _SUPPORT2
            near, qn, r2 = near[inside], qn[inside], r2[inside]
            if not len(near):
                continue
            a = 1.0 - r2 / _SUPPORT2
            f = a * a * a
            rel = w[near] - centre
            dist = np.maximum(np.linalg.norm(rel, axis=1), 1e-12)
            t = np.clip((dist - ra) / (rb - ra), 0.0, 1.0)
            g = t * t * (3.0 - 2.0 * t)
            if jac:
                grad_f = qn * ((-6.0 / _SUPPORT2) * a * a)[:, None] * ir
                grad_g = (6.0 * t * (1.0 - t) / (rb - ra) / dist)[:, None] * rel
                grad = g[:, None] * grad_f + f[:, None] * grad_g           # (m, 3)
                J[near] += v[None, :, None] * np.einsum("mj,mjk->mk", grad, J[near])[:, None, :]
            w[near] += (f * g)[:, None] * v
        if self._neck is not None:
            w, J = self._neck_stage(w, J)
        return (w, J) if jac else w

    def _neck_stage(self, w: np.ndarray, J):
        """The neck's width and length (below the jaw): ``x, z`` scaled about the neck's axis
        by ``1 + k h(y)``, ``y`` lowered by ``L g(y)`` (h, g smoothsteps from the top of the
        neck down)."""
        (kx, kz), length, axis_z, top, full_w, full_l = self._neck
        rows = np.flatnonzero(w[:, 1] < top)           # only the neck moves
        y = w[rows, 1]
        tw = np.clip((top - y) / (top - full_w), 0.0, 1.0)
        tl = np.clip((top - y) / (top - full_l), 0.0, 1.0)
        h, g = tw * tw * (3.0 - 2.0 * tw), tl * tl * (3.0 - 2.0 * tl)
        dh = -6.0 * tw * (1.0 - tw) / (top - full_w)                    # dh/dy
        dg = -6.0 * tl * (1.0 - tl) / (top - full_l)
        x, z = w[rows, 0], w[rows, 2] - axis_z
        out = w.copy()
        out[rows, 0] = x * (1.0 + kx * h)
        out[rows, 1] = y - length * g
        out[rows, 2] = axis_z + z * (1.0 + kz * h)
        if J is not None:
            G = np.zeros((len(rows), 3, 3))
            G[:, 0, 0] = 1.0 + kx * h
            G[:, 0, 1] = kx * x * dh
            G[:, 1, 1] = 1.0 - length * dg
            G[:, 2, 2] = 1.0 + kz * h
            G[:, 2, 1] = kz * z * dh
            J[rows] = np.einsum("mij,mjk->mik", G, J[rows])
        return out, J

    def __call__(self, points: np.ndarray) -> np.ndarray:
        """Warped points: (N, 3) -> (N, 3) float64."""
        p = np.asarray(points, dtype=np.float64).reshape(-1, 3)
        return self._warp(p)

    def jacobian(self, points: np.ndarray) -> np.ndarray:
        """(N, 3, 3) Jacobian ``J[n, i, j] = dW_i / dp_j`` at ``points`` (N, 3), analytic."""
        p = np.asarray(points, dtype=np.float64).reshape(-1, 3)
        return self._warp(p, jac=True)[1]

    def points_and_normals(self, points: np.ndarray, normals: np.ndarray
                           ) -> tuple[np.ndarray, np.ndarray]:
        """Warp points (N, 3) and carry unit normals (N, 3) through the Jacobian (cofactor)."""
        p = np.asarray(points, dtype=np.float64).reshape(-1, 3)
        n = np.asarray(normals, dtype=np.float64).reshape(-1, 3)
        wp, J = self._warp(p, jac=True)
        c1, c2, c3 = J[:, :, 0], J[:, :, 1], J[:, :, 2]
        wn = (n[:, :1] * np.cross(c2, c3) + n[:, 1:2] * np.cross(c3, c1)
              + n[:, 2:] * np.cross(c1, c2))
        wn /= np.maximum(np.linalg.norm(wn, axis=1, keepdims=True), 1e-12)
        return wp, wn
