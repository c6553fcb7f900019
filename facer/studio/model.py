"""What the studio edits, apart from how it is shown: AU sliders, the FACS code, the emotion
plane, presets and clips, as plain Python over a :class:`~facer.character.Character`.

Nothing here imports trame, pyvista or VTK: :class:`StudioModel` turns edits into DOF values
``(1, K)`` (in ``character.dofs`` order) and says what the page should show; the image
pipeline (:mod:`facer.studio.pipeline`) turns values into pictures and the page
(:mod:`facer.studio.app`, :mod:`facer.studio.layout`) binds both to the browser.

AU sliders
----------
One :class:`AUSlider` per FACS action unit the face's AU map serves (``"AU12" in au_map``),
grouped by :data:`REGIONS`. An AU FACS scores one-sidedly (``AU_CATALOGUE[n].sided``) whose
map defines or derives both halves has a left/right split: while split, its two halves
``AU12L`` / ``AU12R`` are set apart, otherwise the bilateral ``AU12``. Intensities are 0..1 in
steps of :data:`STEP` (the letters A-E sit on that grid). A map that defines only halves of an
AU (a glTF with ARKit's ``mouthSmileLeft`` but no bilateral smile) gets just those halves,
always apart; the current face's AUs are
:meth:`StudioModel.aus` and its FACS code :meth:`StudioModel.code`.

The face shown
--------------
``source`` says where the DOF values come from: ``"aus"`` (the sliders, through the AU map),
``"plane"`` (:meth:`EmotionPlane.blend` at the picked point, exactly the plane's face) or
``"clip"`` (the open clip at the current frame). Picking a point of the plane also sets the
sliders to the presets' AU intensities mixed with the plane's weights there (the AU-space
image of the same convex blend), so that the point can be saved as a preset.

View and light
--------------
A face with the render DOFs (:func:`facer.renderdofs.with_render_dofs`; the studio adds them)
shows a clip's lights, tint and camera as ``facer play`` does. :attr:`StudioModel.view` holds
the page's own scales of :data:`VIEW_DOFS` (``camera.distance``, ``light.key``; 1: as the
pose or clip says): the face shown has each of them times its scale, clamped to the DOF's
range. The camera's direction is the scene's own (the page's camera, azimuth and elevation),
to which a clip's ``camera.azimuth`` / ``camera.elevation`` add, as to ``--camera``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from facer.emotion import METHODS, EmotionPlane, Preset
from facer.errors import FacerError, FormatError
from facer.facs import AU_CATALOGUE, CodeError, LetterTable, format_code, parse_code, split_key

__all__ = ["REGIONS", "STEP", "VIEW_DOFS", "AUSlider", "StudioModel", "au_sliders"]

#: Face regions of the AU panel, in panel order, and the FACS numbers each holds.
REGIONS: dict[str, tuple[int, ...]] = {
    "brows": (1, 2, 4),
    "eyes": (5, 7, 41, 42, 43, 44, 45, 46),
    "nose": (9, 38, 39),
    "cheeks": (6, 11, 13, 14, 33, 34, 35),
    "mouth": (8, 10, 12, 15, 16, 17, 18, 19, 20, 22, 23, 24, 25, 28, 32),
    "jaw": (26, 27, 29, 30, 31),
    "head": (21, 51, 52, 53, 54, 55, 56, 57, 58),
    "gaze": (61, 62, 63, 64, 65, 66),
}
_REGION_OF = {n: region for region, numbers in REGIONS.items() for n in numbers}

#: Slider resolution: intensities are kept on this grid (the letters' values lie on it).
STEP = 0.01

#: Render DOFs the page scales (module docstring).
VIEW_DOFS = ("camera.distance", "light.key")


@dataclass(frozen=True)
class AUSlider:
    """One AU of the panel: ``key`` ("AU12"), FACS ``number`` and ``name``, ``region``,
    ``sides`` ("AU12L", "AU12R") when it has a left/right split, else (), and ``bilateral``:
    whether the map serves the AU as a whole (else only its ``sides``, always split)."""

    key: str
    number: int
    name: str
    region: str
    sides: tuple[str, ...] = ()
    bilateral: bool = True

    @property
    def keys(self) -> tuple[str, ...]:
        """Every slider key of this AU: the bilateral one (if served), then its halves."""
        return (self.key, *self.sides) if self.bilateral else self.sides


def au_sliders(au_map) -> list[AUSlider]:
    """The AUs ``au_map`` serves, in region order then FACS number (see the module docstring)."""
    out = []
    for region, numbers in REGIONS.items():
        for n in numbers:
            key = f"AU{n}"
            au = AU_CATALOGUE[n]
            both = key in au_map
            halves = tuple(h for h in (f"{key}L", f"{key}R") if au.sided and h in au_map)
            if not both and not halves:
                continue
            sides = halves if (not both or len(halves) == 2) else ()
            out.append(AUSlider(key, n, au.name, region, sides, bilateral=both))
    return out


def _snap(value: float) -> float:
    """An intensity on the slider grid, clamped to 0..1 (NaN refused)."""
    v = float(value)
    if not math.isfinite(v):
        raise FormatError(f"AU intensity: expected a number in 0..1, got {value!r}")
    return round(min(1.0, max(0.0, v)) / STEP) * STEP if v not in (0.0, 1.0) else v


def _tidy(value: float) -> float:
    """Round-off of the grid removed (0.55000000001 -> 0.55), so letters match exactly."""
    return float(f"{value:.6g}")


class StudioModel:
    """The studio's state over ``character`` (a Character with an AU map).

    Parameters
    ----------
    character : the face.
    presets_folder : the folder presets are read from and saved to; None: the default
        library (``default_folder``), which refuses writes when it is the packaged copy.
    presets : ``{name: Preset}`` of that folder (read by the caller; problems reported there).
    animations : the face file's own animations (``face_animations``), offered as clips.
    """

    def __init__(self, character, presets_folder: Path | None, presets: Mapping[str, Preset],
                 animations: Sequence = ()) -> None:
        if getattr(character, "au_map", None) is None:
            raise FacerError(f"face {character.name!r} has no AU map: the studio's AU panel "
                             "and presets need one (a glTF with ARKit target names, or the "
                             "built-in face)")
        self.character = character
        self.dofs = character.dofs
        self.au_map = character.au_map
        self.letters = LetterTable()
        self.sliders = au_sliders(self.au_map)
        self._slider_of = {k: s for s in self.sliders for k in (s.key, *s.sides)}
        self.values: dict[str, float] = {k: 0.0 for s in self.sliders for k in s.keys}
        self.split: dict[str, bool] = {s.key: not s.bilateral for s in self.sliders if s.sides}
        self.source = "aus"
        self.folder = None if presets_folder is None else Path(presets_folder)
        self.animations = {a.name: a for a in animations}
        self.method = METHODS[0]
        self.point: tuple[float, float] | None = None
        self.weights: dict[str, float] = {}
        self.clip = None
        self.player = None
        self.frame = 0
        self._planes: dict[str, EmotionPlane] = {}
        self.view: dict[str, float] = {n: 1.0 for n in VIEW_DOFS if n in self.dofs}
        self.set_presets(presets)

    # -- AUs -----------------------------------------------------------------------------
    def groups(self) -> dict[str, list[AUSlider]]:
        """``{region: [AUSlider]}`` for the regions the face has AUs in, in panel order."""
        out: dict[str, list[AUSlider]] = {}
        for s in self.sliders:
            out.setdefault(s.region, []).append(s)
        return out

    def aus(self) -> dict[str, float]:
        """The face's non-zero AU intensities ``{key: 0..1}`` (halves of split AUs)."""
        out = {}
        for s in self.sliders:
            keys = s.sides if self.split.get(s.key) else (s.key,)
            for k in keys:
                if self.values[k] > 0.0:
                    out[k] = self.values[k]
        return out

    def code(self) -> str:
        """The FACS code of the sliders (``"6C+12D+25"``)."""
        return format_code(self.aus(), self.letters)

    def letter(self, key: str) -> str:
        """``"0.75 D"``: a slider's intensity and its nearest letter (``"0"`` at zero)."""
        v = self.values[key]
        return "0" if v == 0.0 else f"{v:.2f} {self.letters.nearest(v)}"

    def set_value(self, key: str, value: float) -> bool:
        """Move one slider (``AU12``, ``AU12L``); True if anything changed. Moving a half splits
        the AU, moving the bilateral slider joins it; an AU's exclusive partner (51 / 52, ...)
        goes to zero."""
        if key not in self.values:
            from facer.errors import UnknownNameError

            raise UnknownNameError("AU slider", [key], list(self.values))
        v = _tidy(_snap(value))
        slider = self._slider_of[key]
        changed = self.values[key] != v
        if slider.sides:
            want_split = key != slider.key
            if self.split[slider.key] != want_split:
                changed = True
                self.split[slider.key] = want_split
                if want_split:  # the other half starts where the bilateral slider was
                    for half in slider.sides:
                        self.values[half] = self.values[slider.key]
        self.values[key] = v
        if v > 0.0:
            other = AU_CATALOGUE[slider.number].excludes
            if other is not None and f"AU{other}" in self.values:
                changed |= self.values[f"AU{other}"] != 0.0
                self.values[f"AU{other}"] = 0.0
        if changed:
            self.source = "aus"
        return changed

    def set_split(self, key: str, split: bool) -> None:
        """Split the AU ``key`` into halves (each at the bilateral value) or join them (at the
        halves' mean)."""
        slider = self._slider_of[key]
        if not slider.sides or not slider.bilateral or self.split[slider.key] == bool(split):
            return
        if split:
            for half in slider.sides:
                self.values[half] = self.values[slider.key]
        else:
            mean = sum(self.values[h] for h in slider.sides) / 2.0
            self.values[slider.key] = _tidy(_snap(mean))
        self.split[slider.key] = bool(split)
        self.source = "aus"

    def set_aus(self, aus: Mapping[str, float]) -> None:
        """Put the sliders at ``aus`` (``{key: 0..1}``, every other AU at zero)."""
        for k in self.values:
            self.values[k] = 0.0
        for s in self.sliders:
            if s.sides:
                self.split[s.key] = not s.bilateral
        for key, value in aus.items():
            number, side = split_key(key)
            base = f"AU{number}"
            slider = self._slider_of.get(base)
            if slider is None or not self.serves(key):
                raise self._unserved([key])
            if not side and not slider.bilateral:  # the whole AU: each half the face has
                for half in slider.sides:
                    self.values[half] = _tidy(_snap(value))
                continue
            if side and not slider.sides:  # a half the face cannot split: the symmetric half
                self.values[base] = _tidy(_snap(self.values[base] + value / 2.0))
                continue
            if side:
                self.split[base] = True
            self.values[key if side else base] = _tidy(_snap(value))
        self.source = "aus"

    def serves(self, key: str) -> bool:
        """Whether the sliders can show AU ``key`` (``AU12``, ``AU12L``)."""
        number, side = split_key(key)
        slider = self._slider_of.get(f"AU{number}")
        if slider is None:
            return False
        return side == "" or key in slider.sides or not slider.sides

    def _unserved(self, keys: Sequence[str], code: str | None = None, column: int = 1):
        from facer.errors import UnknownNameError

        served = [s.key for s in self.sliders]
        if code is None:
            return UnknownNameError("AU", keys, served, f"the AU map of {self.character.name!r}")
        numbers = " ".join(str(n) for n in sorted(s.number for s in self.sliders))
        return CodeError(f"{', '.join(keys)} is not in the AU map of face "
                         f"{self.character.name!r}; it serves: {numbers}", code, column)

    def parse_code(self, code: str) -> dict[str, float]:
        """``parse_code`` plus a check that the face serves each AU; :class:`CodeError` (with
        the column of the offending term) otherwise."""
        aus = parse_code(code, self.letters)
        column = 1
        for part in code.split("+"):
            stripped = part.strip()
            if stripped:
                start = column + len(part) - len(part.lstrip())
                for key in parse_code(stripped, self.letters):  # one key, none for "0"
                    if not self.serves(key):
                        raise self._unserved([key], code, start)
            column += len(part) + 1
        return aus

    def set_code(self, code: str) -> bool:
        """Set the sliders from a FACS code; False (nothing changed) when it says what the
        sliders already say. Raises :class:`CodeError` at the column."""
        aus = self.parse_code(code)
        current = self.aus()
        if {k: _tidy(_snap(v)) for k, v in aus.items() if v > 0} == current:
            return False
        self.set_aus(aus)
        return True

    def au_values(self) -> np.ndarray:
        """(1, K) DOF values of the sliders through the AU map."""
        aus = self.aus()
        if not aus:
            return self.dofs.clamp(self.dofs.defaults[None])
        return self.au_map.to_values(aus, self.dofs, missing="ignore")

    # -- presets and the plane -------------------------------------------------------------
    def set_presets(self, presets: Mapping[str, Preset]) -> None:
        self.presets = dict(presets)
        self._planes.clear()

    def plane(self, method: str | None = None) -> EmotionPlane:
        """The emotion plane of the presets, blended by ``method`` (default: the model's)."""
        method = method or self.method
        if method not in self._planes:
            if method not in METHODS:
                from facer.errors import UnknownNameError

                raise UnknownNameError("blend method", [method], METHODS)
            if self._planes:
                self._planes[method] = next(iter(self._planes.values())).with_method(method)
            else:
                self._planes[method] = EmotionPlane.for_character(
                    self.character, self.presets, method=method, missing="ignore")
        return self._planes[method]

    def plane_points(self) -> list[dict]:
        """``[{name, v, a}]``: the plane's presets (a neutral rest pose added if needed)."""
        plane = self.plane()
        return [{"name": n, "v": float(p[0]), "a": float(p[1])}
                for n, p in zip(plane.names, plane.points)]

    def set_method(self, method: str) -> None:
        self.plane(method)
        self.method = method
        if self.point is not None and self.source == "plane":
            self.pick(self.point)

    def pick(self, point: Sequence[float]) -> None:
        """Show the plane's blend at ``point`` (valence, arousal), clipped to [-1, 1]²; the
        sliders take the AU mix, :attr:`weights` the presets' weights there."""
        v, a = (min(1.0, max(-1.0, float(x))) for x in point)
        if not (math.isfinite(v) and math.isfinite(a)):
            raise FormatError(f"emotion plane: expected a finite point, got {tuple(point)}")
        plane = self.plane()
        w = plane.weights([[v, a]])[0]
        self.point = (round(v, 3), round(a, 3))
        self.weights = {n: float(x) for n, x in zip(plane.names, w) if x > 1e-4}
        mix: dict[str, float] = {}
        sided = {k[:-1] for n in self.weights for k in plane.presets[n].aus if k[-1] in "LR"}
        for name, weight in self.weights.items():
            for key, value in plane.presets[name].aus.items():
                keys = (key + "L", key + "R") if key in sided else (key,)
                for k in keys:
                    mix[k] = mix.get(k, 0.0) + weight * value
        self.set_aus({k: v for k, v in mix.items() if _snap(v) > 0.0 and self.serves(k)})
        self.source = "plane"

    def load_preset(self, name: str, variant: str | None = None) -> Preset:
        """Put preset ``name`` (or one of its variants) on the sliders; returns it."""
        if name not in self.presets:
            from facer.errors import UnknownNameError

            raise UnknownNameError("preset", [name], self.presets, "the preset folder")
        preset = self.presets[name]
        shown = preset.variant(variant) if variant else preset
        served = {k: v for k, v in shown.aus.items() if self.serves(k)}
        self.set_aus(served)
        self.point = preset.at
        return preset

    def new_preset(self, name: str, at: Sequence[float], source: str = "",
                   description: str = "", variants: Mapping[str, Mapping[str, float]] | None
                   = None) -> Preset:
        """A Preset of the sliders' AUs; its own checks become :class:`FormatError`."""
        try:
            return Preset(name=name.strip(), at=tuple(float(x) for x in at), aus=self.aus(),
                          source=source, description=description,
                          variants=dict(variants or {}))
        except FacerError:
            raise
        except (ValueError, TypeError) as err:
            raise FormatError(str(err)) from None

    def save_preset(self, preset: Preset) -> Path:
        """Write ``preset`` into the preset folder (validated, atomically, never over another
        file) and add it to the plane."""
        from facer.io.presets import load_preset, save_preset, writable_folder

        path = save_preset(preset, writable_folder(self.folder))
        self.set_presets({**self.presets, preset.name: load_preset(path)})
        return path

    # -- clips -----------------------------------------------------------------------------
    def open_clip(self, path_or_animation: str):
        """Open a clip file (TOML, capture CSV, .anim) or one of the face's own animations
        (by name); returns the :class:`~facer.player.Player`."""
        from facer.io.clips import load_clip
        from facer.player import Player

        text = path_or_animation.strip()
        if text in self.animations:
            clip = self.animations[text].to_clip()
        else:
            if not text:
                raise FormatError("clip: expected a clip file (.toml, .csv, .anim) or one of "
                                  f"the face's animations {sorted(self.animations)}, got ''")
            from facer.io.text import read_bytes

            if not Path(text).is_file():
                read_bytes(text, "clip")  # not found / a folder, as every reader says it
            clip = load_clip(text, self.character)
        player = Player(self.character, clip)
        if len(player) == 0:
            raise FormatError(f"clip {clip.name!r}: it has no frames (range {clip.range})")
        self.clip, self.player, self.frame = clip, player, 0
        self.source = "clip"
        return player

    def set_frame(self, i: int) -> int:
        """Show frame ``i`` of the open clip (clamped to its frames); returns the frame."""
        if self.player is None:
            raise FormatError("no clip is open: open a clip first")
        self.frame = int(min(max(int(i), 0), len(self.player) - 1))
        self.source = "clip"
        return self.frame

    def clip_values(self) -> np.ndarray:
        """(1, K) DOF values of the open clip at the current frame."""
        pose = self.player.pose_at(self.player.times(self.frame, self.frame + 1))
        return self.dofs.remap(pose.values, pose.names) if pose.names != self.dofs.names \
            else pose.values

    # -- view and light ----------------------------------------------------------------------
    def set_view(self, name: str, scale: float) -> bool:
        """Scale the render DOF ``name`` of :data:`VIEW_DOFS` (1: as the pose or clip says);
        True if it changed. Non-finite or negative scales are refused."""
        if name not in self.view:
            from facer.errors import UnknownNameError

            raise UnknownNameError("view control", [name], list(self.view))
        try:
            v = float(scale)
        except (TypeError, ValueError):
            v = math.nan
        if not (math.isfinite(v) and v >= 0.0):
            raise FormatError(f"{name}: expected a scale >= 0, got {scale!r}")
        changed = self.view[name] != v
        self.view[name] = v
        return changed

    def _with_view(self, values: np.ndarray) -> np.ndarray:
        """``values (1, K)`` with the view's scales applied (a new array when any is not 1)."""
        scaled = [(n, s) for n, s in self.view.items() if s != 1.0]
        if not scaled:
            return values
        out = np.array(values, dtype=np.float64)
        for name, s in scaled:
            k = self.dofs.index(name)
            d = self.dofs[name]
            out[:, k] = np.clip(out[:, k] * s, d.min, d.max)
        return out

    # -- the face ----------------------------------------------------------------------------
    def dof_values(self) -> np.ndarray:
        """(1, K) DOF values of what the face shows now (see ``source``), the view's scales
        applied."""
        if self.source == "plane" and self.point is not None:
            values = self.plane().blend([self.point])
        elif self.source == "clip" and self.player is not None:
            values = self.clip_values()
        else:
            values = self.au_values()
        return self._with_view(values)

    def preset_fields(self, preset: Preset) -> dict:
        """The page's preset fields filled from ``preset``."""
        return {"name": preset.name, "valence": preset.at[0], "arousal": preset.at[1],
                "source": preset.source, "description": preset.description,
                "variants": list(preset.variants)}

