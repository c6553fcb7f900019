"""ARKit blendshape names: the 52 names, recognising their spellings, and their FACS AUs.

Faces from capture tools and face kits carry the 52 ARKit blendshape names, spelt in several
ways: ``mouthSmileLeft``, ``mouthSmile_L``, ``MouthSmile_L``, ``mouthSmile.L``,
``mouth_smile_left``, ``blendShape1.mouthSmileLeft``. :func:`arkit_name` maps a spelling to the
ARKit name. Rules, applied in order:

1. a namespace before the last ``.``, ``:`` or ``|`` is dropped when what follows is longer
   than one character (``head:jawOpen``, ``blendShape1.jawOpen``; ``mouthSmile.L`` keeps its
   ``.L``);
2. a side is read from a suffix ``_L`` ``.L`` ``-L`` ``L`` (after a lower-case letter or a
   separator) or ``Left`` / ``left`` (likewise ``R`` / ``Right``), or a prefix ``L_`` /
   ``Left_``;
3. the rest is compared with the ARKit names ignoring case and the separators ``_ - . space``.

Some kits split a shape that ARKit keeps whole (``browInnerUp_L``, ``cheekPuff_R``): such a
half is recognised as ``(browInnerUp, "L")`` and drives only that side's AUs.

:func:`load_arkit_table` reads ``presets/au/arkit52.toml`` (shape -> {AU key: gain}) and
:func:`arkit_au_map` inverts it for a face's targets into AU -> {DOF: gain}, with the file's
playback approximations for AUs no ARKit shape expresses.
"""

from __future__ import annotations

import os
import re
from collections.abc import Iterable, Mapping
from functools import lru_cache
from pathlib import Path

from facer.errors import FormatError, UnknownNameError, excerpt
from facer.numbers import to_float
from facer.tomlpos import read_toml

__all__ = [
    "ARKIT_NAMES",
    "arkit_name",
    "normalise_names",
    "load_arkit_table",
    "arkit_au_entries",
    "arkit_au_map",
    "presets_dir",
]

#: The 52 ARKit blendshape names (ARFaceAnchor.BlendShapeLocation), in Apple's order.
ARKIT_NAMES = (
    "eyeBlinkLeft", "eyeLookDownLeft", "eyeLookInLeft", "eyeLookOutLeft", "eyeLookUpLeft",
    "eyeSquintLeft", "eyeWideLeft",
    "eyeBlinkRight", "eyeLookDownRight", "eyeLookInRight", "eyeLookOutRight", "eyeLookUpRight",
    "eyeSquintRight", "eyeWideRight",
    "jawForward", "jawLeft", "jawRight", "jawOpen",
    "mouthClose", "mouthFunnel", "mouthPucker", "mouthLeft", "mouthRight",
    "mouthSmileLeft", "mouthSmileRight", "mouthFrownLeft", "mouthFrownRight",
    "mouthDimpleLeft", "mouthDimpleRight", "mouthStretchLeft", "mouthStretchRight",
    "mouthRollLower", "mouthRollUpper", "mouthShrugLower", "mouthShrugUpper",
    "mouthPressLeft", "mouthPressRight", "mouthLowerDownLeft", "mouthLowerDownRight",
    "mouthUpperUpLeft", "mouthUpperUpRight",
    "browDownLeft", "browDownRight", "browInnerUp", "browOuterUpLeft", "browOuterUpRight",
    "cheekPuff", "cheekSquintLeft", "cheekSquintRight", "noseSneerLeft", "noseSneerRight",
    "tongueOut",
)

_SEP = re.compile(r"[\s_.\-]+")
_KEY = {_SEP.sub("", n).lower(): n for n in ARKIT_NAMES}
_SUFFIX = re.compile(
    r"^(?P<base>.*?)(?:[_.\-\s]+(?P<s1>left|right|l|r)|(?<=[a-z0-9])(?P<s2>Left|Right|L|R))$",
    re.IGNORECASE)
_PREFIX = re.compile(r"^(?P<s>left|right|l|r)[_.\-\s]+(?P<base>.+)$", re.IGNORECASE)


def _key(text: str) -> str:
    return _SEP.sub("", text).lower()


def arkit_name(name: str) -> tuple[str, str | None] | None:
    """``(ARKit name, side)`` of a blendshape name, or None when it is no ARKit name.

    ``side`` is None for an ARKit name proper (``mouthSmile_L`` -> ``("mouthSmileLeft",
    None)``) and ``"L"`` / ``"R"`` for a half of a shape ARKit keeps whole (``browInnerUp_L`` ->
    ``("browInnerUp", "L")``).
    """
    text = name.strip()
    m = re.match(r"^.*[.:|](?P<rest>[^.:|]{2,})$", text)
    if m:
        text = m.group("rest")
    direct = _KEY.get(_key(text))
    if direct:
        return direct, None
    side = base = None
    m = _SUFFIX.match(text)
    if m and m.group("base"):
        base = m.group("base")
        word = (m.group("s1") or m.group("s2"))
        if len(word) == 1 and m.group("s2") and not m.group("s2").isupper():
            base = None  # a lone lower-case l/r glued to the word is part of it
        else:
            side = "L" if word[0] in "lL" else "R"
    if base is None:
        m = _PREFIX.match(text)
        if not m:
            return None
        base, side = m.group("base"), "L" if m.group("s")[0] in "lL" else "R"
    full = _KEY.get(_key(base) + ("left" if side == "L" else "right"))
    if full:
        return full, None
    whole = _KEY.get(_key(base))
    if whole and not whole.endswith(("Left", "Right")):
        return whole, side
    return None


def normalise_names(names: Iterable[str]) -> dict[str, tuple[str, str | None]]:
    """``{name: (ARKit name, side)}`` for the names that are ARKit spellings (others left out)."""
    out = {}
    for n in names:
        hit = arkit_name(n)
        if hit is not None:
            out[n] = hit
    return out


def presets_dir() -> Path:
    """The ``presets/`` folder shipped with facer (beside the package in a checkout)."""
    here = Path(__file__).resolve()
    for candidate in (here.parents[2] / "presets", here.parents[1] / "data" / "presets"):
        if candidate.is_dir():
            return candidate
    raise FormatError("the presets folder was not found beside the facer package "
                      f"(looked in {here.parents[2] / 'presets'})")


@lru_cache(maxsize=8)
def _load_table(path: str, size: int, mtime_ns: int
                ) -> tuple[dict[str, dict[str, float]], dict[str, dict[str, float]]]:
    """The parsed table; cached by path, size and modification time (an edited file is
    read again)."""
    data, pos = read_toml(path, "ARKit table")

    def gains_of(keypath: tuple[str, ...], entries: object) -> dict[str, float]:
        table = ".".join(keypath)
        table = table if len(table) <= 60 else table[:60] + "..."
        if not isinstance(entries, dict):
            raise pos.error(f"expected a table [{table}] of AU = gain entries, got "
                            f"{type(entries).__name__}", keypath, value=True)
        gains = {}
        for au, gain in entries.items():
            name = excerpt(au)[1:-1] if len(au) <= 60 else excerpt(au)
            if isinstance(gain, bool) or not isinstance(gain, (int, float)):
                raise pos.error(f"[{table}] {name}: expected a number (gain), got "
                                f"{excerpt(gain)}", (*keypath, au), value=True)
            gains[au] = to_float(gain, f"[{table}] {name}: gain", pos.at((*keypath, au), True))
        return gains

    table, approx = {}, {}
    for shape, entries in data.items():
        if not isinstance(entries, dict):
            raise pos.error(f"expected a table [{shape[:60]}] of AU = gain entries, got "
                            f"{type(entries).__name__}", (shape,), value=True)
        entries = dict(entries)
        extra = entries.pop("approximates", None)
        table[shape] = gains_of((shape,), entries)
        if extra is not None:
            approx[shape] = gains_of((shape, "approximates"), extra)
    unknown = [s for s in table if s not in ARKIT_NAMES]
    if unknown:
        raise UnknownNameError("ARKit shape", unknown, ARKIT_NAMES, pos.label((unknown[0],)))
    return table, approx


def load_arkit_table(path: str | Path | None = None, approximations: bool = False,
                     ) -> dict[str, dict[str, float]]:
    """``{ARKit shape: {AU key: gain}}`` from ``presets/au/arkit52.toml`` (or ``path``).

    By default the AUs each shape expresses directly (what captured shape weights measure);
    ``approximations=True`` adds each shape's ``approximates = {...}`` entries, the AUs no
    shape expresses that playback approximates (AU11, AU23, AU25, AU27, AU41, AU43). The result
    is a fresh copy; the file is parsed once per process while its size and modification
    time stay the same.
    """
    path = presets_dir() / "au" / "arkit52.toml" if path is None else Path(path)
    try:
        st = os.stat(path)
        stamp = (st.st_size, st.st_mtime_ns)
    except OSError:
        stamp = (-1, -1)                 # read_toml reports it
    table, approx = _load_table(str(path), *stamp)
    out = {k: dict(v) for k, v in table.items()}
    if approximations:
        for shape, gains in approx.items():
            row = out.setdefault(shape, {})
            for au, gain in gains.items():
                row[au] = row.get(au, 0.0) + gain
    return out


def arkit_au_entries(targets: Mapping[str, str] | Iterable[str],
                     table: Mapping[str, Mapping[str, float]] | None = None,
                     ) -> dict[str, dict[str, float]]:
    """AU -> {DOF: gain} for the ARKit-named targets of a face.

    targets : target names, or ``{target name: DOF name}`` when the DOF driving a target is
        named differently. Names are recognised with :func:`arkit_name`.
    table : shape -> {AU: gain}; default ``load_arkit_table(approximations=True)``, so the AUs
        emotion presets use that no ARKit shape expresses are played approximately.

    An AU drives every target that lists it, with that entry's gain. One-sided shapes give
    one-sided keys (``mouthSmileLeft`` -> ``AU12L``); :class:`facer.facs.AUMap` serves the
    bilateral key from the two halves (``AU12 = AU12L + AU12R``). A whole shape that lists both
    halves of an AU with one gain (``browInnerUp``: ``AU1L``, ``AU1R``) gives the bilateral key
    (``AU1``), from which the map serves each half at half strength. A half of a whole shape
    (``browInnerUp_L``) keeps only its own side's AUs (``AU1L``); if the face also has the whole
    shape, the whole is used and the halves are left out.
    """
    table = load_arkit_table(approximations=True) if table is None else table
    dof_of = dict(targets) if isinstance(targets, Mapping) else {t: t for t in targets}
    found = normalise_names(dof_of)
    wholes = {arkit for arkit, side in found.values() if side is None}
    entries: dict[str, dict[str, float]] = {}

    def add(au: str, dof: str, gain: float) -> None:
        slot = entries.setdefault(au, {})
        slot[dof] = slot.get(dof, 0.0) + gain

    for target, (arkit, side) in found.items():
        if side is not None and arkit in wholes:
            continue
        own: dict[str, float] = {}
        for au, gain in table.get(arkit, {}).items():
            m = re.fullmatch(r"(AU\d+)([LR])", au)
            if side is not None and m and m.group(2) != side:
                continue
            own[au] = own.get(au, 0.0) + gain
        # a whole shape serving both halves of an AU (browInnerUp: AU1L, AU1R) is that AU's
        # bilateral form (AU1); the AU map serves the halves from it at half strength
        for au in [k for k in own if k.endswith("L")]:
            pair = au[:-1] + "R"
            if pair in own and own[pair] == own[au]:
                own[au[:-1]] = own.pop(au)
                del own[pair]
        for au, gain in own.items():
            add(au, dof_of[target], gain)
    return entries


def arkit_au_map(targets: Mapping[str, str] | Iterable[str], name: str = "arkit52",
                 table: Mapping[str, Mapping[str, float]] | None = None):
    """:class:`facer.facs.AUMap` of an ARKit-named face; see :func:`arkit_au_entries`."""
    from facer.facs import AUMap

    return AUMap(arkit_au_entries(targets, table), name=name)
