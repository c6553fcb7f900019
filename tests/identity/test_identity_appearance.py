"""Appearance: skin over the human range from melanin and haemoglobin, a visible blush on
every skin, iris and hair colours, carried by the materials the renderer reads."""

from __future__ import annotations

import numpy as np
import pytest

from facer.identity import Identity, parse_spec
from facer.identity.appearance import DEFAULTS, colours_for, colours_lab, materials_for


def test_the_default_identity_gives_the_default_materials():
    c = colours_for(Identity())
    for key in ("skin", "lips", "iris", "brows", "eyelashes", "hair"):
        assert np.allclose(c[key], DEFAULTS[key], atol=2e-4), key


def test_skin_spans_the_human_range_and_darkens_with_melanin():
    L = [colours_lab(Identity({"melanin": m}))["skin"][0] for m in np.linspace(0, 1, 11)]
    assert np.all(np.diff(L) < 0)
    assert L[0] > 78 and L[-1] < 30         # very fair (L* ~ 80) .. very dark (L* ~ 25)
    for m in (0.0, 0.5, 1.0):
        lab = colours_lab(Identity({"melanin": m}))["skin"]
        assert 5 < lab[1] < 25 and 8 < lab[2] < 30   # skin hues: red-yellow, never grey/green
    pale, ruddy = (colours_lab(Identity({"haemoglobin": h}))["skin"] for h in (0.0, 1.0))
    assert ruddy[1] > pale[1] + 3           # more blood, redder


@pytest.mark.parametrize("melanin", [0.0, 0.5, 1.0])
def test_the_blush_stays_visible_and_red_on_every_skin(melanin):
    lab = colours_lab(Identity({"melanin": melanin}))
    d = lab["flush"] - lab["skin"]
    assert np.linalg.norm(d) > 12           # a full blush: well above a just-noticeable 2.3
    assert d[1] > 8 and d[0] < 0            # redder and darker, never lighter or grey


def test_iris_and_hair_colours():
    blue, brown = (colours_lab(Identity({"iris": x}))["iris"] for x in (0.0, 1.0))
    assert blue[2] < 0 < brown[2] and brown[0] < blue[0]
    blond, black = (colours_lab(Identity({"hair_melanin": x}))["hair"] for x in (0.0, 1.0))
    assert blond[0] > 70 and black[0] < 25
    red = colours_lab(Identity({"hair_red": 1.0, "hair_melanin": 0.3}))["hair"]
    assert red[1] > 20
    grey = colours_lab(Identity({"age": 85}))
    assert abs(grey["hair"][1]) < 5 and grey["hair"][0] > 60 and grey["brows"][0] < grey["hair"][0]


def test_materials_reach_only_the_parts_a_face_has():
    mats = materials_for(parse_spec("young_man"), ["skin", "lips", "iris", "teeth"])
    assert set(mats) == {"skin", "lips", "iris"}
    assert mats["skin"]["blush_strength"] == 1.0 and len(mats["skin"]["color"]) == 3


def test_brows_thin_with_age():
    parts = ["skin", "brows"]
    young, old = (materials_for(parse_spec(f"age={a}"), parts) for a in (25, 85))
    assert "opacity" not in young["brows"] and "opacity" not in old["brows"]  # drawn opaque
    # 60 % cover at 85: the colour a part of opacity 0.6 blends to over the skin
    brows, skin = (np.asarray(colours_for(parse_spec("age=85"))[k]) for k in ("brows", "skin"))
    assert np.allclose(old["brows"]["color"], 0.6 * brows + 0.4 * skin)
    assert np.allclose(young["brows"]["color"], colours_for(parse_spec("age=25"))["brows"])


@pytest.mark.parametrize("melanin", [0.1, 0.5, 0.9])
def test_the_lips_stand_out_more_on_feminine_and_young_faces(melanin):
    """Facial contrast, a cue to sex and age: the lips are darker and redder than the skin by
    more on a feminine face than on a masculine one, and by less at 85 than at 30 (on fair,
    middle and dark skin); the default identity's lips are the renderer's default (above)."""
    def contrast(spec):
        lab = colours_lab(parse_spec(f"melanin={melanin},{spec}"))
        d = lab["lips"] - lab["skin"]
        return -d[0], d[1]                     # how much darker, how much redder

    woman, neither, man = (contrast(f"sex={s}") for s in (1, 0, -1))
    for k in (0, 1):
        assert woman[k] > neither[k] + 1.0 and neither[k] > man[k] + 1.0, (woman, neither, man)
    for sex in (-1, 1):
        young, old = contrast(f"sex={sex},age=30"), contrast(f"sex={sex},age=85")
        assert young[0] > old[0] + 0.5 and young[1] > old[1] + 0.5, (sex, young, old)
    assert man[0] > 0 and man[1] > 3.0          # still lips, never the skin's colour
