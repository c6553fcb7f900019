"""Appearance of an identity: skin, lips, iris, brow and hair colours as part materials.

Skin is a spectral two-layer model, computed with colour-science (imported lazily, only here,
and only when the colours of an appearance are not in the on-disk cache)::

    R(λ) = R_d(λ) · exp(-2 M μ_mel(λ) - melanin) · exp(-H μ_hb(λ))

``R_d`` the bloodless dermis (0.35 .. 0.70, rising from 400 to 650 nm: carotene and bilirubin
absorb blue), ``μ_mel = (λ / 500 nm)^-2`` eumelanin's absorption falling toward the red,
passed twice through the epidermis with ``M = 0.04 + 1.5 melanin^1.3`` (plus a broadband share,
``- melanin``), ``μ_hb`` oxyhaemoglobin's Soret band
(415 nm) and Q bands (542, 577 nm) as Gaussians, ``H = 0.15 + 0.7 haemoglobin``. Reflectance is
integrated under D65 with the CIE 1931 2° observer (colour-science's tabulated illuminant
and colour matching functions at 5 nm) and converted to CIELAB and sRGB. The flush of a blush
is the same skin with ``H + 1.2`` (more blood under the same melanin: a deep red on dark skin,
pink on fair skin), and the lips are the skin with ``0.9 M`` and ``H + 0.9 + 0.6 sex - 0.35 old``
(``old`` = (age - 30) / 55 in 0..1): the lips stand out from the skin more on feminine and young
faces, less on masculine and old ones — the facial contrast that is a cue to sex (Russell 2009,
"A sex difference in facial contrast and its exaggeration by cosmetics", *Perception* 38;
Stephen & McKeegan 2010, "Lip colour affects perceived sex typicality and attractiveness of
human faces", *Perception* 39) and falls with age (Porcheron, Mauger & Russell 2013, "Aspects
of facial contrast decrease with age and are cues for age perception", *PLoS ONE* 8(3)).

The spectral integrals are tabulated once over a grid of melanin (41) x haemoglobin (23, from
-0.6 to 1.6 in steps of 0.1: the lips' extra blood reaches beyond the skin's 0..1) and kept in
the cache folder (:mod:`facer.cachedir`); an identity's colours are a bilinear look-up and
numpy CIELAB -> sRGB, so only the first identity on a machine imports colour-science.

Every colour is calibrated in CIELAB so that the default identity gives the renderer's default
materials exactly (``colour(p) + Lab_default - colour(p_default)``): appearance is continuous
through the default face. Iris and hair colours are piecewise-linear in CIELAB through anchor
colours (blue, green, hazel, brown, dark brown; platinum, blond, light brown, brown, black) with
pheomelanin toward copper and greying with age (from 35: up to 90 % toward grey-white at 80).
"""

from __future__ import annotations

import functools
import hashlib

import numpy as np

from facer.identity.params import PARAMS, Identity
from facer.identity.warp import age_share

__all__ = ["materials_for", "colours_for", "thinned", "SKIN_PART_NAMES", "DEFAULTS"]

#: Mesh parts coloured as skin (the lips get their own colour).
SKIN_PART_NAMES = ("skin", "face", "head", "ears", "neck", "body", "eyelids")

#: The renderer's default colours (facer.render.shading.DEFAULT_MATERIALS) the default
#: identity reproduces, sRGB 0..1.
DEFAULTS = {
    "skin": (0.80, 0.60, 0.50), "blush": (0.72, 0.20, 0.20), "lips": (0.74, 0.42, 0.40),
    "iris": (0.33, 0.22, 0.13), "brows": (0.22, 0.15, 0.10), "eyelashes": (0.08, 0.06, 0.05),
    "hair": (0.22, 0.15, 0.10),
}
DEFAULT_BLUSH_STRENGTH = 0.6
_KEYS = ("skin", "flush", "lips", "iris", "brows", "eyelashes", "hair")
_FORMAT = 2
_IRIS = ((0.0, (0.36, 0.47, 0.58)), (0.3, (0.36, 0.42, 0.26)), (0.5, (0.45, 0.34, 0.18)),
         (0.75, (0.33, 0.22, 0.13)), (1.0, (0.14, 0.08, 0.05)))
_HAIR = ((0.0, (0.86, 0.80, 0.66)), (0.35, (0.66, 0.52, 0.33)), (0.6, (0.40, 0.28, 0.18)),
         (0.75, (0.22, 0.15, 0.10)), (1.0, (0.06, 0.05, 0.05)))
_COPPER = (0.55, 0.22, 0.10)
_GREY = (0.80, 0.77, 0.72)
_APPEARANCE = ("melanin", "haemoglobin", "iris", "hair_melanin", "hair_red", "age",
               "hair_length", "sex")
_DEFAULT = {p.name: p.default for p in PARAMS}


def _skin_reflectance(wl: np.ndarray, melanin: float, haemoglobin: float, extra_blood=0.0,
                      melanin_share=1.0) -> np.ndarray:
    M = melanin_share * (0.04 + 1.5 * melanin ** 1.3)
    H = 0.15 + 0.7 * haemoglobin + extra_blood
    t = np.clip((wl - 400.0) / 250.0, 0.0, 1.0)
    dermis = 0.35 + 0.35 * t * t * (3 - 2 * t)
    mu_mel = (wl / 500.0) ** -2.0

    def g(c, w):
        return np.exp(-0.5 * ((wl - c) / w) ** 2)

    mu_hb = 6.0 * g(415, 17) + 0.9 * g(542, 14) + 1.0 * g(577, 11) + 0.03
    return dermis * np.exp(-2.0 * M * mu_mel - melanin_share * melanin) * np.exp(-H * mu_hb)


_GRID_M = np.linspace(0.0, 1.0, 41)                 # melanin
_GRID_H = np.round(np.linspace(-0.6, 1.6, 23), 12)  # haemoglobin (the skin's 0..1 and beyond)
_SPECTRAL = (("skin", 0.0, 1.0), ("flush", 1.2, 1.0), ("lips", 0.9, 0.9))
_ANCHORS = [c for _, c in _IRIS] + [c for _, c in _HAIR] + [
    _COPPER, _GREY, DEFAULTS["skin"], DEFAULTS["blush"], DEFAULTS["lips"], DEFAULTS["iris"],
    DEFAULTS["brows"], DEFAULTS["eyelashes"], DEFAULTS["hair"]]


def _build_tables() -> np.ndarray:
    import colour  # lazily: importing colour-science takes 1-3 s

    wl = np.arange(380.0, 781.0, 5.0)
    shape = colour.SpectralShape(380, 780, 5)
    cmfs = colour.MSDS_CMFS["CIE 1931 2 Degree Standard Observer"].copy().align(shape).values
    d65 = colour.SDS_ILLUMINANTS["D65"].copy().align(shape).values
    weights = cmfs * d65[:, None] / np.sum(cmfs[:, 1] * d65)                 # (L, 3)
    grids = np.empty((len(_SPECTRAL), len(_GRID_M), len(_GRID_H), 3))
    for s, (_, blood, share) in enumerate(_SPECTRAL):
        R = np.array([[_skin_reflectance(wl, float(m), float(h), blood, share) for h in _GRID_H]
                      for m in _GRID_M])                                     # (M, H, L)
        grids[s] = colour.XYZ_to_Lab(R @ weights)
    anchors = np.array([colour.XYZ_to_Lab(colour.sRGB_to_XYZ(np.array(c, float)))
                        for c in _ANCHORS])
    return np.concatenate([grids.ravel(), anchors.ravel()])


@functools.lru_cache(maxsize=1)
def _tables() -> tuple[np.ndarray, np.ndarray]:
    """(spectral Lab grids (3, M, H, 3), anchor Labs (A, 3)): built once with colour-science,
    then kept on disk (the cache folder)."""
    from facer.cachedir import cache_file, load_array, save_array

    size = len(_SPECTRAL) * len(_GRID_M) * len(_GRID_H) * 3 + 3 * len(_ANCHORS)
    key = repr((_FORMAT, _GRID_M.size, _GRID_H.size, _SPECTRAL, _ANCHORS, _IRIS, _HAIR))
    path = cache_file("identity-colours", hashlib.sha1(key.encode()), 20)
    flat = load_array(path, (size,), np.float64)
    if flat is None:
        flat = _build_tables()
        save_array(path, flat)
    cut = size - 3 * len(_ANCHORS)
    return (flat[:cut].reshape(len(_SPECTRAL), len(_GRID_M), len(_GRID_H), 3),
            flat[cut:].reshape(-1, 3))


def _bilinear(grid: np.ndarray, m: float, h: float) -> np.ndarray:
    x = np.clip(m, 0, 1) * (len(_GRID_M) - 1)
    y = (np.clip(h, _GRID_H[0], _GRID_H[-1]) - _GRID_H[0]) / (_GRID_H[1] - _GRID_H[0])
    i, j = min(int(x), len(_GRID_M) - 2), min(int(y), len(_GRID_H) - 2)
    fx, fy = x - i, y - j
    return ((1 - fx) * (1 - fy) * grid[i, j] + fx * (1 - fy) * grid[i + 1, j]
            + (1 - fx) * fy * grid[i, j + 1] + fx * fy * grid[i + 1, j + 1])


def lab_to_srgb(lab: np.ndarray) -> np.ndarray:
    """CIELAB (D65, 2°) ``(..., 3)`` -> sRGB 0..1 (the CIE and IEC 61966-2-1 formulas)."""
    lab = np.asarray(lab, float)
    fy = (lab[..., 0] + 16.0) / 116.0
    f = np.stack([fy + lab[..., 1] / 500.0, fy, fy - lab[..., 2] / 200.0], axis=-1)
    e = 6.0 / 29.0
    xyz = np.where(f > e, f ** 3, 3 * e * e * (f - 4.0 / 29.0)) * np.array([0.95047, 1.0,
                                                                               1.08883])
    M = np.array([[3.2404542, -1.5371385, -0.4985314], [-0.9692660, 1.8760108, 0.0415560],
                  [0.0556434, -0.2040259, 1.0572252]])
    rgb = np.clip(xyz @ M.T, 0.0, 1.0)
    return np.where(rgb <= 0.0031308, 12.92 * rgb, 1.055 * rgb ** (1 / 2.4) - 0.055)


#: The lips' extra blood (in H) per unit of sex and of ``old`` (see the module doc).
LIP_CONTRAST_SEX, LIP_CONTRAST_AGE = 0.6, 0.35


def lip_blood(v: dict) -> float:
    """The lips' blood beyond the skin's, as a shift of the haemoglobin parameter (H = 0.15 +
    0.7 h): positive on feminine and young faces, negative on masculine and old ones, 0 for the
    default identity. ``v`` holds "sex" and "age"."""
    old, _ = age_share(v["age"])
    return (LIP_CONTRAST_SEX * v["sex"] - LIP_CONTRAST_AGE * old) / 0.7


def _raw_labs(v: dict) -> dict[str, np.ndarray]:
    """CIELAB of every coloured part for appearance values ``v`` (before calibration)."""
    grids, anchors = _tables()
    h = float(np.clip(v["haemoglobin"], 0.0, 1.0))
    out = {name: _bilinear(grids[s], v["melanin"], h + (lip_blood(v) if name == "lips" else 0.0))
           for s, (name, _, _) in enumerate(_SPECTRAL)}
    ni, nh = len(_IRIS), len(_HAIR)

    def lerp(xs, labs, x):
        return np.array([np.interp(x, xs, labs[:, k]) for k in range(3)])

    out["iris"] = lerp([a for a, _ in _IRIS], anchors[:ni], v["iris"])
    hair = lerp([a for a, _ in _HAIR], anchors[ni:ni + nh], v["hair_melanin"])
    copper, grey_lab = anchors[ni + nh], anchors[ni + nh + 1]
    hair = hair + v["hair_red"] * (1.0 - 0.6 * v["hair_melanin"]) * (copper - hair)
    grey = 0.9 * float(np.clip((v["age"] - 35.0) / 45.0, 0.0, 1.0)) ** 1.3
    out["hair"] = hair + grey * (grey_lab - hair)
    # a shaved head: stubble is a shadow of the hair's colour over the skin
    t = float(np.clip(v["hair_length"] / 0.25, 0.0, 1.0))
    out["hair"] = out["hair"] + 0.6 * (1.0 - t * t * (3.0 - 2.0 * t)) * (out["skin"]
                                                                         - out["hair"])
    out["brows"] = hair + 0.6 * grey * (grey_lab - hair)
    lash = hair.copy()
    lash[0] *= 0.5
    out["eyelashes"] = lash
    return out


def _defaults_lab() -> dict[str, np.ndarray]:
    _, anchors = _tables()
    base = len(_IRIS) + len(_HAIR) + 2
    names = ("skin", "blush", "lips", "iris", "brows", "eyelashes", "hair")
    out = {k: anchors[base + i] for i, k in enumerate(names)}
    out["flush"] = out["skin"] + DEFAULT_BLUSH_STRENGTH * (out.pop("blush") - out["skin"])
    return out


def colours_for(identity: Identity) -> dict[str, tuple[float, float, float]]:
    """{"skin", "flush", "lips", "iris", "brows", "eyelashes", "hair": sRGB 0..1} of an
    identity (calibrated so the default identity gives :data:`DEFAULTS`)."""
    v = {k: float(identity[k]) for k in _APPEARANCE}
    raw = _raw_labs(v)
    ref = _raw_labs({k: _DEFAULT[k] for k in _APPEARANCE})
    target = _defaults_lab()
    out = {}
    for k in _KEYS:
        lab = raw[k] + target[k] - ref[k]
        lab[0] = np.clip(lab[0], 1.0, 99.0)
        out[k] = tuple(float(x) for x in lab_to_srgb(lab))
    return out


def colours_lab(identity: Identity) -> dict[str, np.ndarray]:
    """The same colours as CIELAB (what the tests and docs measure)."""
    v = {k: float(identity[k]) for k in _APPEARANCE}
    raw, ref, target = _raw_labs(v), _raw_labs({k: _DEFAULT[k] for k in _APPEARANCE}), \
        _defaults_lab()
    return {k: raw[k] + target[k] - ref[k] for k in _KEYS}


def materials_for(identity: Identity, parts) -> dict[str, dict]:
    """{part: material keys} for the parts of a mesh (only parts it has). Skin parts carry the
    skin colour and the identity's flush as their blush colour (full strength); brows thin
    with age (their cover falls from 1 at 30 to 0.6 at 85: :func:`thinned`)."""
    c = colours_for(identity)
    out: dict[str, dict] = {}
    for part in parts:
        if part in SKIN_PART_NAMES:
            out[part] = {"color": c["skin"], "blush_color": c["flush"], "blush_strength": 1.0}
        elif part == "lips":
            out[part] = {"color": c["lips"], "blush_color": c["flush"], "blush_strength": 0.5}
        elif part in ("iris", "brows", "eyelashes", "hair"):
            out[part] = {"color": c[part]}
    if "brows" in out:  # brows thin with age: sparser, down to 60 % cover at 85
        old, _ = age_share(identity["age"])
        if old > 0:
            out["brows"]["color"] = thinned(c["brows"], c["skin"], 1.0 - 0.4 * old)
    return out


def thinned(hair, skin, cover: float) -> tuple[float, float, float]:
    """The colour of hair covering ``cover`` (0..1) of the skin beneath: the two colours
    mixed as the renderer would blend a part of that opacity over the skin (the shading is
    linear in the colour, so the part stays opaque: drawn once, and named in masks)."""
    h, k = np.asarray(hair, float), np.asarray(skin, float)
    return tuple(float(x) for x in cover * h + (1.0 - cover) * k)
