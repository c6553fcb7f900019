"""Anthropometric measures of a face mesh from its landmarks, and the adult norms they meet.

Every measure is a distance in cm between landmarks of a built character (``face.landmarks``
and its rest points), named after the soft-tissue landmarks of anthropometry::

    en-en      intercanthal width        inner canthi                 |x_L - x_R|
    ex-ex      biocular width            outer canthi                 |x_L - x_R|
    en-ex      palpebral fissure length  inner to outer canthus       3-D distance, mean of L/R
    ps-pi      palpebral fissure height  upper to lower lid margin    largest gap, mean of L/R
    iris       visible iris diameter     the cornea's limbus          horizontal extent
    al-al      nasal width               alar wings                   |x_L - x_R|
    ch-ch      mouth width               lip corners (cheilion)       |x_L - x_R|
    zy-zy      bizygomatic width         zygion (cheekbone arches)    |x_L - x_R|
    n-me       face height               nasion to menton             vertical
    n-sn       upper face to subnasale   nasion to subnasale          vertical
    sn-me      lower face height         subnasale to menton          vertical
    sn-sto     upper lip height          subnasale to stomion         vertical
    sto-me     lower lip and chin        stomion to menton            vertical

Norms. Ranges are adult means +- about one standard deviation, men and women pooled, from
L. G. Farkas, *Anthropometry of the Head and Face*, 2nd ed., Raven Press 1994 (North
American Caucasian norms, tables of the orbits, nose, lips and face) and Farkas, Katic and
Forrest, "International anthropometric study of facial morphology in various ethnic
groups/races", J. Craniofac. Surg. 16 (2005) 615-646. The visible iris (horizontal visible
iris diameter, 11-12 mm) is from Rüfer, Schröder and Erb, "White-to-white corneal diameter",
Cornea 24 (2005) 259-261. The thirds: the lower face (sn-me) is about 1.1-1.35 times the
middle (n-sn) in Farkas' tables (n-sn ~ 50-57 mm, sn-me ~ 60-72 mm), and the upper lip takes
about a third of the lower face (sn-sto / sn-me ~ 0.30-0.36; the classical one to two).
"""

from __future__ import annotations

import numpy as np

__all__ = ["NORMS", "measure", "eye_units"]

#: measure -> (low, high) in cm: the default face must fall inside each (see the module doc).
NORMS: dict[str, tuple[float, float]] = {
    "en-ex": (2.6, 3.4),
    "ps-pi": (1.0, 1.2),
    "iris": (1.1, 1.2),
    "en-en": (3.0, 3.6),
    "ex-ex": (8.8, 9.8),
    "al-al": (3.5, 4.3),
    "ch-ch": (5.0, 5.6),
    "zy-zy": (13.0, 13.4),
    "n-me": (10.5, 12.0),
    "sn-me/n-sn": (1.1, 1.35),
    "sn-sto/sn-me": (0.30, 0.36),
}


def _pair(p: np.ndarray, lm: dict, name: str) -> float:
    return float(abs(p[lm[f"{name}_L"], 0] - p[lm[f"{name}_R"], 0]))


def measure(face, points: np.ndarray | None = None) -> dict[str, float]:
    """{measure: cm (or ratio)} of a built-in face at rest (or at ``points`` (n, 3))."""
    from facer.face.build import eye_slit_vertices, part_vertices

    p = face.mesh.points.astype(np.float64) if points is None else np.asarray(points, float)
    lm = face.landmarks
    out: dict[str, float] = {}
    out["en-en"] = _pair(p, lm, "eye_inner")
    out["ex-ex"] = _pair(p, lm, "eye_outer")
    length, height, iris = [], [], []
    for side in "LR":
        length.append(np.linalg.norm(p[lm[f"eye_inner_{side}"]] - p[lm[f"eye_outer_{side}"]]))
        upper, lower = eye_slit_vertices(face, side)
        height.append(np.abs(p[upper, 1] - p[lower, 1]).max())
        eye = part_vertices(face, f"eye_{side}")
        iris_v = np.unique(face.mesh.triangles[face.mesh.parts["iris"]])
        iris_v = np.intersect1d(iris_v, eye)
        iris.append(np.ptp(p[iris_v, 0]))
    out["en-ex"] = float(np.mean(length))
    out["ps-pi"] = float(np.mean(height))
    out["iris"] = float(np.mean(iris))
    out["al-al"] = _pair(p, lm, "nose_wing")
    out["ch-ch"] = _pair(p, lm, "lip_corner")
    out["zy-zy"] = _pair(p, lm, "zygion")
    y = {k: float(p[lm[k], 1]) for k in ("nasion", "subnasale", "menton", "stomion_upper")}
    out["n-me"] = y["nasion"] - y["menton"]
    out["n-sn"] = y["nasion"] - y["subnasale"]
    out["sn-me"] = y["subnasale"] - y["menton"]
    out["sn-sto"] = y["subnasale"] - y["stomion_upper"]
    out["sto-me"] = y["stomion_upper"] - y["menton"]
    out["sn-me/n-sn"] = out["sn-me"] / out["n-sn"]
    out["sn-sto/sn-me"] = out["sn-sto"] / out["sn-me"]
    return out


def eye_units(face, points: np.ndarray | None = None) -> dict[str, float]:
    """Heights below the eyes in units of E (the distance between the eyeball centres):
    {"mouth": stomion, "chin": the chin's most forward point, "menton"} (positive below)."""
    p = face.mesh.points.astype(np.float64) if points is None else np.asarray(points, float)
    from facer.face.sculpt import EYE_CENTRES

    lm = face.landmarks
    e = float(np.linalg.norm(EYE_CENTRES[0] - EYE_CENTRES[1]))
    y0 = float(EYE_CENTRES[:, 1].mean())
    return {k: (y0 - float(p[lm[v], 1])) / e
            for k, v in (("mouth", "stomion_upper"), ("chin", "chin"), ("menton", "menton"))}
