"""The action-unit catalogue (FACS 2002 numbering: names, regions, which AUs FACS scores
one-sidedly, the exclusive pairs) and AU keys (``AU12``, ``AU12L``): making, splitting, ordering."""

from __future__ import annotations

import re
from collections.abc import Mapping
from dataclasses import dataclass


from facer.errors import FormatError, UnknownNameError, excerpt


@dataclass(frozen=True)
class AU:
    """One action unit of the catalogue.

    number : FACS number.      name : FACS name ("lip corner puller").
    muscles : muscular basis ("" for movements without a single muscle).
    sided : FACS scores it one-sidedly (``L12``, ``R12A``).
    excludes : the number of the AU it cannot occur with (head/eye direction pairs), or None.
    """

    number: int
    name: str
    muscles: str
    sided: bool
    excludes: int | None = None

    @property
    def key(self) -> str:
        return f"AU{self.number}"


#: FACS exclusive pairs: the two directions of one head or eye movement.
EXCLUSIVE_PAIRS: tuple[tuple[int, int], ...] = (
    (51, 52), (53, 54), (55, 56), (57, 58), (61, 62), (63, 64), (65, 66),
)

# number, name, muscular basis, sided  (source: Ekman & Friesen, FACS 2002; see docs/facs.md)
_CATALOGUE_ROWS: tuple[tuple[int, str, str, bool], ...] = (
    (1, "inner brow raiser", "frontalis, pars medialis", True),
    (2, "outer brow raiser", "frontalis, pars lateralis", True),
    (4, "brow lowerer", "corrugator supercilii, depressor supercilii, procerus", True),
    (5, "upper lid raiser", "levator palpebrae superioris", True),
    (6, "cheek raiser", "orbicularis oculi, pars orbitalis", True),
    (7, "lid tightener", "orbicularis oculi, pars palpebralis", True),
    (8, "lips toward each other", "orbicularis oris", False),
    (9, "nose wrinkler", "levator labii superioris alaeque nasi", True),
    (10, "upper lip raiser", "levator labii superioris", True),
    (11, "nasolabial deepener", "zygomaticus minor", True),
    (12, "lip corner puller", "zygomaticus major", True),
    (13, "sharp lip puller", "levator anguli oris (caninus)", True),
    (14, "dimpler", "buccinator", True),
    (15, "lip corner depressor", "depressor anguli oris (triangularis)", True),
    (16, "lower lip depressor", "depressor labii inferioris", True),
    (17, "chin raiser", "mentalis", False),
    (18, "lip pucker", "incisivii labii superioris and inferioris", False),
    (19, "tongue show", "", False),
    (20, "lip stretcher", "risorius with platysma", True),
    (21, "neck tightener", "platysma", False),
    (22, "lip funneler", "orbicularis oris", False),
    (23, "lip tightener", "orbicularis oris", False),
    (24, "lip pressor", "orbicularis oris", False),
    (25, "lips part", "depressor labii inferioris, or relaxed mentalis / orbicularis oris", False),
    (26, "jaw drop", "masseter; relaxed temporalis and internal pterygoid", False),
    (27, "mouth stretch", "pterygoids, digastric", False),
    (28, "lip suck", "orbicularis oris", False),
    (29, "jaw thrust", "", False),
    (30, "jaw sideways", "", True),
    (31, "jaw clencher", "masseter", False),
    (32, "lip bite", "", False),
    (33, "cheek blow", "", False),
    (34, "cheek puff", "", True),
    (35, "cheek suck", "", False),
    (38, "nostril dilator", "nasalis, pars alaris", False),
    (39, "nostril compressor", "nasalis, pars transversa; depressor septi nasi", False),
    (41, "lid droop", "relaxed levator palpebrae superioris", True),
    (42, "slit", "orbicularis oculi", True),
    (43, "eyes closed", "relaxed levator palpebrae superioris", True),
    (44, "squint", "orbicularis oculi, pars palpebralis", True),
    (45, "blink", "relaxed levator palpebrae + orbicularis oculi", False),
    (46, "wink", "orbicularis oculi", True),
    (51, "head turn left", "", False),
    (52, "head turn right", "", False),
    (53, "head up", "", False),
    (54, "head down", "", False),
    (55, "head tilt left", "", False),
    (56, "head tilt right", "", False),
    (57, "head forward", "", False),
    (58, "head back", "", False),
    (61, "eyes turn left", "lateral and medial recti", False),
    (62, "eyes turn right", "lateral and medial recti", False),
    (63, "eyes up", "superior / inferior recti and obliques", False),
    (64, "eyes down", "superior / inferior recti and obliques", False),
    (65, "walleye", "lateral recti", False),
    (66, "cross-eye", "medial recti", False),
)


def _build_catalogue() -> dict[int, AU]:
    partner = {a: b for a, b in EXCLUSIVE_PAIRS} | {b: a for a, b in EXCLUSIVE_PAIRS}
    return {n: AU(n, name, muscles, sided, partner.get(n))
            for n, name, muscles, sided in _CATALOGUE_ROWS}


#: FACS number -> :class:`AU`, in number order.
AU_CATALOGUE: Mapping[int, AU] = _build_catalogue()

_KEY_RE = re.compile(r"AU([0-9]{1,3})([LR]?)")  # ASCII digits; AU numbers < 1000


def au_key(number: int, side: str = "") -> str:
    """``au_key(12, "L") -> "AU12L"``; ``side`` is ``""``, ``"L"`` or ``"R"``."""
    if side not in ("", "L", "R"):
        raise ValueError(f"AU side: expected '', 'L' or 'R', got {excerpt(side)}")
    return f"AU{int(number)}{side}"


def split_key(key: str, where: str | None = None) -> tuple[int, str]:
    """``"AU12L" -> (12, "L")``. The number must be in :data:`AU_CATALOGUE`."""
    m = _KEY_RE.fullmatch(key) if isinstance(key, str) else None
    prefix = f"{where}: " if where else ""
    if m is None:
        raise FormatError(f"{prefix}expected an AU key like 'AU12', 'AU12L' or 'AU12R', "
                          f"got {excerpt(key)}")
    number = int(m.group(1))
    if number not in AU_CATALOGUE:
        raise UnknownNameError("AU", [key], [a.key for a in AU_CATALOGUE.values()], where)
    return number, m.group(2)


def _key_order(key: str) -> tuple[int, int]:
    number, side = split_key(key)
    return number, ("", "L", "R").index(side)
