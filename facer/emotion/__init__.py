"""Emotion presets and the emotion plane: faces blended by (valence, arousal).

One module a job::

    presets   Preset (a FACS-coded expression at a point of the plane), load_presets,
              presets_values / preset_values (a character's DOF values via its AU map),
              POINT_TOLERANCE
    plane     EmotionPlane: N presets' points and DOF values, blended at any points (P, 2)
    methods   the blending methods' weights (polar, the default; barycentric; gradient band),
              METHODS, DEFAULT_METHOD, and their per-point reference

The public names of all three are importable from ``facer.emotion`` itself.
"""

from __future__ import annotations

from facer.emotion.methods import DEFAULT_METHOD, METHODS
from facer.emotion.plane import EmotionPlane
from facer.emotion.presets import (POINT_TOLERANCE, Preset, load_presets, preset_values,
                                   presets_values)

__all__ = [
    "Preset",
    "EmotionPlane",
    "METHODS",
    "DEFAULT_METHOD",
    "load_presets",
    "preset_values",
    "presets_values",
]
