"""Animations of a glTF file as facer channels, and facer curves as glTF samplers.

:class:`WeightsAnimation` holds one glTF animation as :class:`~facer.channel.Channel` objects
keyed in seconds, one per facer DOF it drives: morph targets by their target names, joints by
``<joint>.rx|ry|rz`` and ``<joint>.tx|ty|tz``. :func:`clip_weights` samples what a
:class:`~facer.clip.Clip` gives a character; :func:`sampler_curves` re-expresses channels on one time base as glTF sampler data,
exactly where a glTF sampler can (``STEP``, ``LINEAR``, ``CUBICSPLINE``).
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from facer.errors import UnknownNameError
from facer.io.gltf.container import GltfWarning

__all__ = ["WeightsAnimation", "weights_animation_from_samples", "clip_weights",
           "sampler_curves", "clip_times"]


@dataclass(frozen=True, eq=False)
class WeightsAnimation:
    """Morph-weight curves of one animation: ``{target name: Channel}`` keyed in seconds.

    name : the animation's name
    channels : {target name: :class:`~facer.channel.Channel`}; targets not listed keep their
        default weight
    interpolation : how the file stored the keys (``"STEP"``, ``"LINEAR"``, ``"CUBICSPLINE"``),
        ``"mixed"`` when samplers differ; informational
    unused : glTF channels of the animation facer does not play, each with the reason
    (``channels`` may also hold joint DOFs ``<joint>.rx|ry|rz`` from node rotations and
    ``<joint>.tx|ty|tz`` from node translations)
    """

    name: str
    channels: Mapping[str, object]
    interpolation: str = "CUBICSPLINE"
    unused: tuple[str, ...] = ()

    @property
    def span(self) -> tuple[float, float]:
        """(first, last) key time over all channels; (0, 0) with no keys."""
        spans = [c.span for c in self.channels.values() if len(c)]
        if not spans:
            return (0.0, 0.0)
        return (min(s[0] for s in spans), max(s[1] for s in spans))

    def to_clip(self, fps: float = 30.0):
        """A :class:`~facer.clip.Clip` of DOF channels (the targets' morph DOFs, named as the
        targets, as :func:`load_gltf` names them, and joint DOFs), range = the keys' span
        (its end snapped to a whole frame within 1/1000 of one), at ``fps``."""
        from facer.clip import Clip, ClipChannel, target_kind

        channels = [ClipChannel(n if target_kind(n)[0] == "dof" else f"dof:{n}", c,
                                f"animation {self.name!r}")
                    for n, c in self.channels.items()]
        t0, t1 = self.span
        # key times come as float32: a span a hair short of whole frames keeps its last frame
        frames = (t1 - t0) * fps
        if abs(frames - round(frames)) < 1e-3:
            t1 = t0 + round(frames) / fps
        return Clip(channels, fps=fps, range=(t0, t1), name=self.name)

    def evaluate(self, t: np.ndarray | float, names: Sequence[str] | None = None) -> np.ndarray:
        """(T, C) weights at times ``t`` (T,) for ``names`` (default: the channels' order)."""
        from facer.channel import ChannelSet

        names = list(self.channels) if names is None else list(names)
        unknown = [n for n in names if n not in self.channels]
        if unknown:
            raise UnknownNameError("animated target", unknown, self.channels,
                                   f"animation {self.name!r}")
        t = np.atleast_1d(np.asarray(t, dtype=np.float64))
        if not names:
            return np.zeros((len(t), 0))
        return ChannelSet([self.channels[n] for n in names], names).evaluate(t)



def _span_value_slope(ch, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Value and slope of channel ``ch`` at times inside its key range (not at stepped spans)."""
    times = ch.times
    j = np.clip(np.searchsorted(times, t, side="right") - 1, 0, len(times) - 2)
    h = times[j + 1] - times[j]
    u = (t - times[j]) / h
    a, b, c, d = ch.coefficients[j].T
    return ((a * u + b) * u + c) * u + d, ((3 * a * u + 2 * b) * u + c) / h


def _hermite_on_grid(ch, grid: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """(values, in-slopes, out-slopes) of ``ch`` at ``grid`` times (which contain its keys) so
    that the cubic Hermite spline through them is ``ch`` exactly; None when impossible."""
    k = len(ch)
    g = len(grid)
    if k == 0:
        return np.full(g, ch.default), np.zeros(g), np.zeros(g)
    t0, t1 = ch.span
    before, after = grid < t0, grid > t1
    modes = ch.extrapolate
    for side, mask, mode in (("before", before, modes[0]), ("after", after, modes[1])):
        if mask.any() and mode not in ("constant", "linear"):
            return None
    if k > 1 and ch.stepped.any():
        return None
    values = np.empty(g)
    s_in = np.empty(g)
    s_out = np.empty(g)
    inside = ~(before | after)
    own = np.searchsorted(grid, ch.times)
    if k > 1:
        v, s = _span_value_slope(ch, grid[inside])
        values[inside], s_in[inside], s_out[inside] = v, s, s
    values[own] = ch.values
    s_in[own] = ch.slopes_in
    s_out[own] = ch.slopes_out
    for mask, end, mode in ((before, 0, modes[0]), (after, -1, modes[1])):
        slope = 0.0
        if mode == "linear":
            slope = float(ch.slopes_in[0] if end == 0 else ch.slopes_out[-1])
        if mask.any():
            values[mask] = ch.values[end] + slope * (grid[mask] - ch.times[end])
            s_in[mask] = s_out[mask] = slope
        # the key at the end meets the extrapolation with the extrapolation's slope
        if end == 0:
            s_in[own[0]] = slope
        else:
            s_out[own[-1]] = slope
    return values, s_in, s_out


def sampler_curves(channels: Sequence, fps: float, name: str):
    """Sampler data for channels sharing one input: (interpolation, times (K,), output)."""
    keyed = [c for c in channels if len(c)]
    if not keyed:
        values = np.array([[c.default for c in channels]])
        return "STEP", np.zeros(1), values.reshape(-1)
    grid = np.unique(np.concatenate([c.times for c in keyed]))
    # STEP: every channel stepped throughout (or constant)
    if all(len(c) < 2 and c.extrapolate == ("constant", "constant") or
           (len(c) >= 2 and c.stepped.all()) for c in channels):
        values = np.stack([c.evaluate(grid) for c in channels], axis=1)
        return "STEP", grid, values.reshape(-1)
    data = [_hermite_on_grid(c, grid) for c in channels]
    if any(d is None for d in data):
        warnings.warn(f"animation {name!r}: a curve has a stepped span among smooth ones or "
                      f"cyclic extrapolation inside the animation; sampled at {fps:g} fps with "
                      "LINEAR keys (not exact between samples)", GltfWarning, stacklevel=3)
        t0, t1 = grid[0], grid[-1]
        dense = np.arange(t0, t1, 1.0 / fps) if t1 > t0 else np.array([t0])
        grid = np.unique(np.concatenate([dense, grid]))
        values = np.stack([c.evaluate(grid) for c in channels], axis=1)
        return "LINEAR", grid, values.reshape(-1)
    values = np.stack([d[0] for d in data], axis=1)       # (K, M)
    s_in = np.stack([d[1] for d in data], axis=1)
    s_out = np.stack([d[2] for d in data], axis=1)
    if len(grid) > 1:
        secant = np.diff(values, axis=0) / np.diff(grid)[:, None]
        scale = max(1.0, float(np.abs(secant).max()))
        if (np.allclose(s_out[:-1], secant, rtol=0, atol=1e-9 * scale)
                and np.allclose(s_in[1:], secant, rtol=0, atol=1e-9 * scale)):
            return "LINEAR", grid, values.reshape(-1)
    out = np.stack([s_in, values, s_out], axis=1)         # (K, 3, M): a_k, v_k, b_k
    return "CUBICSPLINE", grid, out.reshape(-1)


def weights_animation_from_samples(name: str, target_names: Sequence[str], times: np.ndarray,
                                   weights: np.ndarray) -> WeightsAnimation:
    """A :class:`WeightsAnimation` of sampled weights: ``times (T,)``, ``weights (T, M)``
    in ``target_names`` order, linear between samples (what a player produces)."""
    from facer.channel import Channel

    times = np.asarray(times, dtype=np.float64)
    weights = np.asarray(weights, dtype=np.float64)
    if weights.shape != (len(times), len(target_names)):
        from facer.errors import shape_error

        raise shape_error("sampled weights", f"shape ({len(times)}, {len(target_names)})",
                          weights.shape)
    return WeightsAnimation(name, {n: Channel.from_arrays(times, weights[:, j], "linear",
                                                          "linear", name=n)
                                   for j, n in enumerate(target_names)}, "LINEAR")


def clip_weights(character, clip, fps: float | None = None) -> WeightsAnimation:
    """The morph weights a :class:`~facer.clip.Clip` gives ``character``, sampled.

    Frames ``t0 + i / fps`` over the clip's range (its last time included), ``fps`` default
    the clip's; the rig is applied (groups, expressions, clamping, AU maps, the emotion
    plane), so any clip works. Linear between samples.
    """
    times = clip_times(clip, fps)
    pose = clip.evaluate(times, character)
    weights = character.rig.morph_weights(character.pose_values(pose), character.morphs.names)
    return weights_animation_from_samples(clip.name or "clip", character.morphs.names, times,
                                          weights)



def clip_times(clip, fps: float | None = None) -> np.ndarray:
    """(T,) sample times of ``clip``: ``t0 + i / fps`` over its range, its last time included
    (``fps`` default the clip's)."""
    fps = clip.fps if fps is None else float(fps)
    t0, t1 = clip.range
    count = int(math.floor((t1 - t0) * fps + 1e-9)) + 1
    times = t0 + np.arange(count) / fps
    if times[-1] < t1 - 1e-9:
        times = np.append(times, t1)
    return times

