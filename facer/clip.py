"""Clips: keyframe channels bound by name to DOFs, AUs, emotion coordinates and preset weights.

A clip is a frame rate, a playback range ``[t0, t1]``, a loop flag and channels. Each channel
(a :class:`~facer.channel.Channel`) has a *target*, one of four kinds:

========  ===========================  ===============================================
kind      target                       the channel's value
========  ===========================  ===============================================
emotion   ``valence``, ``arousal``     a coordinate of the emotion plane (both needed)
preset    ``preset:<name>``            the weight of an emotion preset (0..1)
au        ``AU12``, ``AU12L``, ...     an AU intensity (0..1); files may write letters
dof       any other name               the DOF's value (radians for joints)
========  ===========================  ===============================================

``dof:<name>`` and ``au:<key>`` force a kind (a DOF whose name looks like an AU key).

Layer rule
----------
Every layer is an offset from the DOF defaults ``d`` (K,), offsets add in DOF space, and the
sum is clamped once, at the end. For times ``t`` (T,)::

    x(t) = clamp( d + E(t) + Σ_p w_p(t)·(q_p − d) + Σ_a I_a(t)·G_a + Σ_k (v_k(t) − d_k)·e_k )

* ``E(t) = plane.blend(valence(t), arousal(t)) − d``: the emotion trajectory, blended by
  ``EmotionPlane.for_character(character, method=clip.emotion_method)`` (zero when the clip
  has no coordinates);
* ``w_p``: preset weights; ``q_p`` the plane's values of preset ``p`` (its AUs through the
  character's AU map), so a weight of 1 is exactly the face the plane shows at that preset;
* ``I_a``: AU intensities; ``G_a`` (K,) the AU map's gains (``AUMap.matrix``), so an AU
  channel adds ``gain · intensity``, exactly what the AU map means by that AU;
* ``v_k``: a DOF channel's value, added as its offset from the DOF's default (alone, it sets
  the DOF to ``v_k``);
* ``clamp``: each DOF to ``[min, max]`` (:meth:`DOFSet.clamp`; NaN raises).

So a blink loop on ``AU45`` plays over an emotion tour, and a jaw channel adds to the jaw the
emotion already opened. A channel without keys contributes nothing.

Looping: with ``loop = True`` times are wrapped into the range before evaluation,
``t' = t0 + ((t − t0) mod (t1 − t0))``; without it, the channels' own extrapolation decides
what happens outside their keys.

``Clip.bind(character)`` resolves names once (DOF columns, the AU gain matrix, the plane, the
preset values) into a :class:`BoundClip` whose :meth:`BoundClip.evaluate` is a single
vectorised pass: one :meth:`ChannelSet.evaluate` for all channels, then matrix products.
Unknown DOF and preset names raise :class:`~facer.errors.UnknownNameError` listing the known
ones, prefixed with the channel's source (``clips/smile.toml:12:10``) when it came from a
file. An AU the character's AU map cannot serve (a valid AU its face cannot show) warns and
moves nothing by default, so a clip written in AUs plays on any face with an AU map
(``bind(character, missing="error")`` refuses it instead).
"""

from __future__ import annotations

import re
import warnings
import weakref
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from facer.channel import Channel, ChannelSet
from facer.dof import Pose
from facer.errors import DuplicateNameError, FacerError, NonFiniteError, ShapeError, \
    UnknownNameError, excerpt
from facer.numbers import MAX_MAGNITUDE

if TYPE_CHECKING:  # pragma: no cover
    from facer.character import Character

__all__ = ["Clip", "ClipChannel", "BoundClip", "ClipError", "ClipWarning", "target_kind", "KINDS",
           "EMOTION_COORDINATES"]

#: A clip plays at most MAX_FPS frames per second and holds at most MAX_FRAMES frames (its
#: range times its fps); times are at most MAX_MAGNITUDE seconds from zero.
MAX_FPS = 10_000
MAX_FRAMES = 2**31

KINDS = ("emotion", "preset", "au", "dof")
EMOTION_COORDINATES = ("valence", "arousal")
_AU_RE = re.compile(r"AU\d+[LR]?")


class ClipWarning(UserWarning):
    """Part of a clip cannot act on a character (an AU its face cannot show)."""


class ClipError(FacerError, ValueError):
    """A clip is inconsistent (a missing emotion coordinate, a bad range, no AU map).

    ``message`` is the text without its place; ``where`` the channel's source
    (``"clips/x.toml:12:10"``) or None.
    """

    def __init__(self, message: str, where: str | None = None) -> None:
        self.message = message
        self.where = where
        super().__init__(f"{where}: {message}" if where else message)


def target_kind(target: str) -> tuple[str, str]:
    """``target -> (kind, name)``: ``"AU12L" -> ("au", "AU12L")``,
    ``"preset:happy" -> ("preset", "happy")``, ``"jaw.rx" -> ("dof", "jaw.rx")``."""
    if not isinstance(target, str) or not target.strip():
        raise ClipError(f"channel target: expected a non-empty name, got {excerpt(target)}")
    target = target.strip()
    prefix, sep, rest = target.partition(":")
    if sep:
        kind = prefix.strip().lower()
        if kind in ("preset", "dof", "au"):
            rest = rest.strip()
            if not rest:
                raise ClipError(f"channel target {excerpt(target)}: expected a name after '{prefix}:'")
            return kind, rest
    if target in EMOTION_COORDINATES:
        return "emotion", target
    if _AU_RE.fullmatch(target):
        return "au", target
    return "dof", target


@dataclass(frozen=True, eq=False)
class ClipChannel:
    """A channel and its target.

    target : as written (``"AU12L"``, ``"preset:happy"``, ``"jaw.rx"``).
    channel : the keyframe :class:`Channel` (values in the target's units).
    where : the channel's source for messages (``"clips/smile.toml:12"``) or None.
    kind, name : from :func:`target_kind`.
    """

    target: str
    channel: Channel
    where: str | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.channel, Channel):
            raise TypeError(f"ClipChannel {excerpt(self.target)}: expected a Channel, got "
                            f"{type(self.channel).__name__}")
        kind, name = target_kind(self.target)
        if kind == "au":
            from facer.facs import split_key

            split_key(name, self.where)
        object.__setattr__(self, "kind", kind)
        object.__setattr__(self, "name", name)

    def label(self) -> str:
        return f"{self.where}: channel {excerpt(self.target)}" if self.where else \
            f"channel {excerpt(self.target)}"


class Clip:
    """Channels with their targets, a frame rate, a playback range and a loop flag.

    Parameters
    ----------
    channels : :class:`ClipChannel` items, or ``{target: Channel}``.
    fps : frames per second (> 0).
    range : ``(t0, t1)`` seconds, ``t0 <= t1``; default: from the first to the last key of
        all channels (``(0, 0)`` without keys).
    loop : wrap times into the range (see the module docstring).
    name : a label; ``emotion_method`` : the plane's blending method (None: its default).
    source : the file the clip came from, or None.
    """

    def __init__(self, channels: Iterable[ClipChannel] | Mapping[str, Channel] = (),
                 fps: float = 30.0, range: tuple[float, float] | None = None,
                 loop: bool = False, name: str = "", emotion_method: str | None = None,
                 source: str | None = None) -> None:
        if isinstance(channels, Mapping):
            channels = [ClipChannel(t, ch) for t, ch in channels.items()]
        self.channels: tuple[ClipChannel, ...] = tuple(channels)
        for c in self.channels:
            if not isinstance(c, ClipChannel):
                raise TypeError(f"Clip: expected ClipChannel items, got {type(c).__name__}")
        if isinstance(fps, bool) or not isinstance(fps, (int, float)) or not (
                0 < fps <= MAX_FPS):
            raise ClipError(f"clip fps: expected a positive number of at most {MAX_FPS}, got "
                            f"{excerpt(fps)}")
        self.fps = float(fps)
        self.loop = bool(loop)
        self.name = name
        self.emotion_method = emotion_method
        self.source = source
        seen: dict[tuple[str, str], ClipChannel] = {}
        for c in self.channels:
            key = (c.kind, c.name)
            if key in seen:
                first = seen[key]
                raise DuplicateNameError(
                    f"{c.label()}: a second channel for {c.kind} {excerpt(c.name)} (the first is "
                    f"{first.where or 'earlier'}); give each target one channel")
            seen[key] = c
        coords = [c for c in self.channels if c.kind == "emotion"]
        keyed = [c for c in coords if len(c.channel)]
        if len(coords) == 1:
            other = "arousal" if coords[0].name == "valence" else "valence"
            raise ClipError(f"channel {coords[0].target!r}: an emotion trajectory needs both "
                            f"valence and arousal channels; '{other}' is missing",
                            coords[0].where)
        if len(keyed) == 1:
            empty = next(c for c in coords if not len(c.channel))
            raise ClipError(f"channel {empty.target!r}: an emotion trajectory needs keys in "
                            f"both valence and arousal; this one has none", empty.where)
        if range is None:
            spans = [c.channel.span for c in self.channels if len(c.channel)]
            range = (min(s[0] for s in spans), max(s[1] for s in spans)) if spans else (0, 0)
        try:
            t0, t1 = (float(x) for x in range)
        except (TypeError, ValueError):
            raise ClipError(f"clip range: expected (t0, t1), got {excerpt(range)}") from None
        if not (abs(t0) <= MAX_MAGNITUDE and abs(t1) <= MAX_MAGNITUDE) or t1 < t0:
            raise ClipError(f"clip range: expected t0 <= t1 of magnitude at most "
                            f"{MAX_MAGNITUDE:g}, got ({t0:g}, {t1:g})")
        if (t1 - t0) * self.fps > MAX_FRAMES:
            raise ClipError(f"clip range: expected at most {MAX_FRAMES} frames, got "
                            f"{(t1 - t0) * self.fps:.3g} ({t1 - t0:g} s at {self.fps:g} fps)")
        self.range = (t0, t1)
        self._bound: dict[tuple[int, str], tuple[weakref.ref, BoundClip]] = {}

    # -- description ---------------------------------------------------------------------
    @property
    def duration(self) -> float:
        return self.range[1] - self.range[0]

    @property
    def targets(self) -> tuple[str, ...]:
        return tuple(c.target for c in self.channels)

    @property
    def layers(self) -> dict[str, tuple[ClipChannel, ...]]:
        """Channels grouped by kind, in layer order (emotion, preset, au, dof)."""
        return {k: tuple(c for c in self.channels if c.kind == k) for k in KINDS}

    def __len__(self) -> int:
        return len(self.channels)

    def __getitem__(self, target: str) -> Channel:
        for c in self.channels:
            if c.target == target or c.name == target:
                return c.channel
        raise UnknownNameError("clip channel", [target], self.targets, self.source)

    def __repr__(self) -> str:
        kinds = ", ".join(f"{len(v)} {k}" for k, v in self.layers.items() if v)
        return (f"Clip({excerpt(self.name)}, {self.fps:g} fps, range {self.range[0]:g}..{self.range[1]:g}"
                f" s{', loop' if self.loop else ''}, channels: {kinds or 'none'})")

    # -- time ----------------------------------------------------------------------------
    def wrap(self, times: np.ndarray) -> np.ndarray:
        """Times as the channels see them: wrapped into the range when looping."""
        times = np.asarray(times, dtype=np.float64)
        t0, t1 = self.range
        if not self.loop or t1 <= t0:
            return times
        return t0 + np.mod(times - t0, t1 - t0)

    # -- evaluation ----------------------------------------------------------------------
    def bind(self, character: Character, missing: str = "warn") -> BoundClip:
        """Names resolved on ``character`` (cached per character).

        ``missing``: what an AU channel does when the character's AU map cannot serve its AU
        (the face cannot show it): ``"warn"`` (default: a :class:`ClipWarning` naming the
        AUs and their channels; they move nothing), ``"ignore"`` or ``"error"``
        (:class:`UnknownNameError`). Unknown DOFs and presets always raise.
        """
        if missing not in ("warn", "ignore", "error"):
            raise ValueError(f"missing: expected 'warn', 'ignore' or 'error', got {excerpt(missing)}")
        key = (id(character), missing)
        hit = self._bound.get(key)
        if hit is not None and hit[0]() is character:
            return hit[1]
        bound = BoundClip(self, character, missing)
        try:
            self._bound[key] = (weakref.ref(character), bound)
        except TypeError:            # an object without weak references: not cached
            pass
        return bound

    def evaluate(self, times: np.ndarray | float, character: Character) -> Pose:
        """DOF values at ``times (T,)`` in ``character.dofs`` order, by the layer rule."""
        return self.bind(character).evaluate(times)


class BoundClip:
    """A clip with its names resolved on one character; :meth:`evaluate` is one pass.

    Attributes: ``clip``, ``character``, ``dofs`` (the character's DOFSet).
    """

    def __init__(self, clip: Clip, character: Character, missing: str = "warn") -> None:
        self.clip = clip
        self.character = character
        dofs = self.dofs = character.dofs
        d = dofs.defaults
        live = [c for c in clip.channels if len(c.channel)]
        self._set = ChannelSet([c.channel for c in live], [c.target for c in live])
        cols = {k: np.array([i for i, c in enumerate(live) if c.kind == k], dtype=np.intp)
                for k in KINDS}
        self._cols = cols
        # DOF channels: columns of the DOFs they drive
        dof_ch = [live[i] for i in cols["dof"]]
        unknown = [c for c in dof_ch if c.name not in dofs]
        if unknown:
            raise UnknownNameError("DOF", [c.name for c in unknown], dofs.names,
                                   self._where(unknown[0]))
        self._dof_idx = dofs.indices([c.name for c in dof_ch])
        self._dof_default = d[self._dof_idx]
        # AU channels: the AU map's gains
        au_ch = [live[i] for i in cols["au"]]
        self._gains = np.zeros((0, len(dofs)))
        if au_ch:
            au_map = self._au_map(au_ch[0])
            absent = [c for c in au_ch if c.name not in au_map]
            if absent and missing == "error":
                raise UnknownNameError("AU", [c.name for c in absent], au_map.keys,
                                       self._where(absent[0]) + f" (AU map of "
                                       f"{excerpt(character.name)})")
            if absent and missing == "warn":
                where = "; ".join(f"{c.name} ({c.where or 'channel ' + repr(c.target)})"
                                  for c in absent)
                warnings.warn(f"clip {excerpt(clip.name)}: the AU map of {excerpt(character.name)} has no "
                              f"entry for {where}; those channels move nothing (known: "
                              f"{', '.join(au_map.keys)})", ClipWarning, stacklevel=4)
            self._gains = au_map.matrix([c.name for c in au_ch], dofs, missing="ignore")
        # emotion plane and presets: a preset's values are the plane's row for it, so a
        # preset weight of 1 shows exactly what the plane shows at the preset's point
        self._plane = None
        emo = [live[i] for i in cols["emotion"]]
        preset_ch = [live[i] for i in cols["preset"]]
        if emo or preset_ch:
            from facer.emotion import EmotionPlane

            if character.au_map is None:
                first = (emo or preset_ch)[0]
                raise ClipError(f"channel {excerpt(first.target)}: emotion channels need a character "
                                f"with an AU map (presets are AU combinations); "
                                f"{excerpt(character.name)} has none", first.where)
            self._plane = EmotionPlane.for_character(character, method=clip.emotion_method)
            names = list(self._plane.names)
            unknown = [c for c in preset_ch if c.name not in names]
            if unknown:
                raise UnknownNameError("emotion preset", [c.name for c in unknown], names,
                                       self._where(unknown[0]))
            rows = [names.index(c.name) for c in preset_ch]
            self._preset_offsets = np.asarray(self._plane.values, dtype=np.float64)[rows] - d
        if emo:
            order = {c.name: i for i, c in zip(cols["emotion"], emo)}
            self._emotion_cols = np.array([order["valence"], order["arousal"]], dtype=np.intp)

    def _where(self, c: ClipChannel) -> str:
        return c.label()

    def _au_map(self, first: ClipChannel):
        if self.character.au_map is None:
            from facer.facs import no_au_map_error

            raise ClipError(f"channel {excerpt(first.target)}: "
                            f"{no_au_map_error(self.character, 'AU channels need')}", first.where)
        return self.character.au_map

    def channel_values(self, times: np.ndarray | float) -> np.ndarray:
        """(T, C) raw channel values (after loop wrapping), columns as ``channel_names``."""
        t = np.asarray(times, dtype=np.float64).reshape(-1)
        return self._set.evaluate(self.clip.wrap(t))

    @property
    def channel_names(self) -> tuple[str, ...]:
        return self._set.names

    def evaluate(self, times: np.ndarray | float) -> Pose:
        """:class:`Pose` at ``times (T,)`` over the character's DOFs (module layer rule)."""
        t = np.asarray(times, dtype=np.float64)
        if t.ndim > 1:
            raise ShapeError(f"clip times: expected a scalar or (T,) array, got shape {t.shape}")
        t = t.reshape(-1)
        if not np.all(np.isfinite(t)):
            raise NonFiniteError(f"clip {excerpt(self.clip.name)}: expected finite times")
        dofs = self.dofs
        v = self.channel_values(t)                               # (T, C)
        out = np.broadcast_to(dofs.defaults, (t.size, len(dofs))).copy()
        cols = self._cols
        if cols["emotion"].size:
            blended = np.asarray(self._plane.blend(v[:, self._emotion_cols]), dtype=np.float64)
            if blended.shape != out.shape:
                raise ShapeError(f"emotion plane blend: expected shape {out.shape}, got "
                                 f"{blended.shape}")
            out += blended - dofs.defaults
        if cols["preset"].size:
            out += v[:, cols["preset"]] @ self._preset_offsets
        if cols["au"].size:
            out += v[:, cols["au"]] @ self._gains
        if cols["dof"].size:
            out[:, self._dof_idx] += v[:, cols["dof"]] - self._dof_default
        where = self.clip.source or f"clip {excerpt(self.clip.name)}"
        return Pose(dofs.names, dofs.clamp(out, where=where))
