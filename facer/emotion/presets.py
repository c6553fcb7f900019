r"""Emotion presets: FACS-coded expressions placed on the (valence, arousal) plane.

A :class:`Preset` is a FACS-coded expression placed at a point of the plane
``x = valence`` (sad -1 ... happy +1), ``y = arousal`` (relaxed -1 ... excited +1), after
Russell's circumplex (Russell 1980). Its DOF values come from the character's AU map
(:func:`preset_values`). :func:`load_presets` reads a folder of them; the plane that blends
them is :mod:`facer.emotion.plane`.

Sources: Russell, J. A. (1980), A circumplex model of affect, J. Personality and Social
Psychology 39(6).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from facer.errors import UnknownNameError, excerpt, shape_error
from facer.facs import format_code, split_key

if TYPE_CHECKING:  # pragma: no cover
    from facer.character import Character

__all__ = ["Preset", "POINT_TOLERANCE", "load_presets", "preset_values", "presets_values"]

#: Two presets closer than this are "at one point".
POINT_TOLERANCE = 1e-6


def _check_aus(aus: Mapping[str, float], what: str) -> dict[str, float]:
    out = {}
    for key, value in aus.items():
        split_key(key, what)
        if isinstance(value, bool) or not isinstance(value, (int, float, np.floating,
                                                             np.integer)):
            raise TypeError(f"{what}: {key}: expected a number, got {excerpt(value)}")
        value = float(value)
        if not (math.isfinite(value) and 0.0 <= value <= 1.0):
            raise ValueError(f"{what}: {key}: expected an intensity in 0..1, got {value}")
        out[key] = value
    return out


@dataclass(frozen=True, eq=True)
class Preset:
    """A named expression at a point of the emotion plane.

    name : unique in its folder.
    at : (valence, arousal), each in [-1, 1].
    aus : {AU key: intensity 0..1}, e.g. ``{"AU6": 0.55, "AU12": 0.75}``.
    source : where the AU combination and the coordinate come from.
    variants : {variant name: aus}, other AU combinations of the same emotion.
    description : free text.   path : the file it was read from, if any.
    """

    name: str
    at: tuple[float, float]
    aus: dict[str, float]
    source: str = ""
    variants: dict[str, dict[str, float]] = field(default_factory=dict)
    description: str = ""
    path: str | None = field(default=None, compare=False)

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name.strip():
            raise ValueError(f"preset name: expected a non-empty string, got {excerpt(self.name)}")
        at = tuple(float(v) for v in self.at)
        if len(at) != 2:
            raise shape_error(f"preset {excerpt(self.name)}: at", "(valence, arousal)", at)
        if not all(math.isfinite(v) and -1.0 <= v <= 1.0 for v in at):
            raise ValueError(f"preset {excerpt(self.name)}: at: expected (valence, arousal) in "
                             f"[-1, 1]², got {at}")
        object.__setattr__(self, "at", at)
        object.__setattr__(self, "aus", _check_aus(self.aus, f"preset {excerpt(self.name)}"))
        object.__setattr__(self, "variants", {
            str(k): _check_aus(v, f"preset {excerpt(self.name)} variant {excerpt(k)}")
            for k, v in self.variants.items()})

    @property
    def code(self) -> str:
        """The AUs as a FACS code (``"6C+12D"``)."""
        return format_code(self.aus)

    def variant(self, name: str) -> Preset:
        """This preset with the AUs of variant ``name`` (same point and source)."""
        if name not in self.variants:
            raise UnknownNameError("variant", [name], self.variants, f"preset {excerpt(self.name)}")
        return replace(self, aus=dict(self.variants[name]), variants={})


def load_presets(folder: str | Path | None = None) -> dict[str, Preset]:
    """Read and validate every ``*.toml`` preset of a folder: ``{name: Preset}``.

    ``folder`` defaults to :func:`facer.io.presets.default_folder`: ``$FACER_PRESETS`` if set,
    else the ``presets/emotions`` folder of the source checkout the package runs from, else
    the copy shipped inside the package (``facer/data/presets/emotions``).
    """
    from facer.io.presets import load_folder

    return load_folder(folder)


def presets_values(presets: Sequence[Preset], character: Character,
                   missing: str = "warn") -> np.ndarray:
    """(N, K) absolute DOF values of ``presets`` on ``character`` (via ``character.au_map``).

    ``missing``: what an AU the character's map does not define does (``"warn"``: moves
    nothing and warns once, naming the AUs; ``"error"``; ``"ignore"``).
    """
    au_map = getattr(character, "au_map", None)
    if au_map is None:
        from facer.facs import no_au_map_error

        raise no_au_map_error(character, "presets need to become DOF values")
    keys: dict[str, None] = {}
    for p in presets:
        keys.update(dict.fromkeys(p.aus))
    intens = {k: np.array([p.aus.get(k, 0.0) for p in presets]) for k in keys}
    if not presets:
        return np.empty((0, len(character.dofs)))
    if not intens:
        return np.repeat(character.dofs.clamp(character.dofs.defaults[None]), len(presets), 0)
    return au_map.to_values(intens, character.dofs, missing=missing)


def preset_values(preset: Preset, character: Character, variant: str | None = None,
                  missing: str = "warn") -> np.ndarray:
    """(K,) absolute DOF values of one preset (or one of its variants) on ``character``."""
    if variant is not None:
        preset = preset.variant(variant)
    return presets_values([preset], character, missing)[0]

