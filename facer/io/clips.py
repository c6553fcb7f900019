"""Clips in and out: the TOML clip format, and :func:`load_clip` for every clip source.

:func:`load_clip` reads, by extension (or, failing that, by content):

* ``.toml``: a clip in the schema below;
* ``.anim``: CSE169 keyframes (with the ``.skel`` beside it; :mod:`facer.io.anim`);
* ``.csv``: a captured performance, OpenFace 2.x / 1.x, Py-Feat or Live Link Face
  (:mod:`facer.io.capture`).

TOML clip schema
----------------
::

    name = "blink"                # optional (default: the file's stem)
    fps = 30                      # optional, > 0 (default 30)
    range = [0.0, 4.0]            # optional [t0, t1] seconds (default: first..last key)
    loop = true                   # optional (default false): wrap time into the range
    emotion_method = "barycentric"  # optional: the emotion plane's blending method
    tangents = "smooth"           # optional: tangents of keys written [t, v] (default smooth)
    letters = { C = 0.6 }         # optional: intensity letter values for AU keys (A-E)

    [[channel]]                   # one table per channel
    target = "AU45"               # a DOF, an AU key, "valence" / "arousal", "preset:<name>"
    extrapolate = "cycle"         # or [before, after]: constant | linear | cycle |
                                  #   cycle_offset | bounce  (default "constant")
    tangents = "flat"             # optional: this channel's default for [t, v] keys
    keys = [                      # [time, value], [time, value, both], [time, value, in, out]
      [0.0, 0.0],
      [0.1, 1.0, "flat"],
      [0.2, "C", "flat", "smooth"],   # AU channels may give an intensity letter
    ]

Tangents are ``flat``, ``linear``, ``smooth``, ``step``, ``clamped`` or a number (value per
second); see :mod:`facer.channel`. Targets and the rule that combines them: :mod:`facer.clip`.

Errors name the file and the line (and column) of the offending table, key or value:
unknown keys of the file or of a channel (the known ones listed), keys out of order,
duplicate times, bad tangent or extrapolation words, letters outside A-E or on non-AU
channels, AU numbers FACS does not have, presets not in the preset folder, an emotion
coordinate without its partner, two channels on one target; and, when a ``character`` is
given, DOFs it does not have (AUs its face cannot show warn: :mod:`facer.clip`). A file is read completely and
checked before anything is returned: nothing is half-loaded.

:func:`save_clip` writes this format atomically (temporary file, checked by reading it back,
then renamed).
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from os import PathLike
from pathlib import Path
from typing import TYPE_CHECKING, Any

from facer.channel import EXTRAPOLATION_MODES, TANGENT_RULES, Channel, ChannelKeyError, Key
from facer.clip import Clip, ClipChannel, ClipError, target_kind
from facer.errors import FacerError, FormatError, UnknownNameError, excerpt
from facer.io.atomic import atomic_path
from facer.numbers import to_float
from facer.tomlpos import TomlPositions, loads, read_toml

if TYPE_CHECKING:  # pragma: no cover
    from facer.character import Character

__all__ = ["load_clip", "read_clip_toml", "parse_clip_toml", "save_clip", "clip_to_toml",
           "TOP_KEYS", "CHANNEL_KEYS"]

PathArg = str | PathLike[str]

TOP_KEYS = ("name", "description", "fps", "range", "loop", "emotion_method", "tangents",
            "letters", "channel")
CHANNEL_KEYS = ("target", "extrapolate", "tangents", "keys")
_KEY_FIELDS = ("time", "value", "tangent_in", "tangent_out")


# ------------------------------------------------------------------------------------------
# Dispatch
# ------------------------------------------------------------------------------------------

def load_clip(path: PathArg, character: Character | None = None, **options: Any) -> Clip:
    """Read a clip from a ``.toml`` clip, a CSE169 ``.anim`` or a capture ``.csv``.

    With a ``character``, names are checked against it (errors say file:line) and the clip is
    bound to it, so playing it cannot fail on a name later. ``options`` go to the reader:
    ``skel``, ``fps`` for ``.anim``; ``format``, ``face_id``, ``gaps``, ``fps``,
    ``timecode_fps``, ``rotation_units``, ``rotation_signs`` for captures.
    """
    path = Path(path)
    kind = _kind(path)
    if kind == "toml":
        if options:
            raise TypeError(f"load_clip: a TOML clip takes no options, got {sorted(options)}")
        return read_clip_toml(path, character)
    if kind == "anim":
        from facer.io.anim import read_anim_clip

        clip = read_anim_clip(path, skel=options.pop("skel", None), character=character,
                              **options)
    else:
        from facer.io.capture import load_capture

        clip = load_capture(path, character, **options)
    if character is not None:
        try:
            clip.bind(character)
        except ClipError as err:
            raise _located(err) from None
    return clip


def clip_kind(path: PathArg) -> str:
    """``"toml" | "anim" | "capture"``: the reader :func:`load_clip` uses for ``path``."""
    return _kind(Path(path))


def _kind(path: Path) -> str:
    suffix = path.suffix.lower()
    if suffix == ".toml":
        return "toml"
    if suffix == ".anim":
        return "anim"
    if suffix in (".csv", ".tsv", ".txt"):
        return "capture"
    try:
        with path.open("r", encoding="utf-8", errors="replace") as fh:
            head = fh.read(4096)
    except OSError as err:
        raise FormatError(f"cannot read clip: {err.strerror}", path) from None
    first = head.lstrip().split(None, 1)[0] if head.strip() else ""
    if first.startswith("animation"):
        return "anim"
    line = head.lstrip().splitlines()[0] if head.strip() else ""
    if line.count(",") >= 2 and "=" not in line:
        return "capture"
    return "toml"


# ------------------------------------------------------------------------------------------
# TOML in
# ------------------------------------------------------------------------------------------

def read_clip_toml(path: PathArg, character: Character | None = None) -> Clip:
    """Read a TOML clip (schema in the module docstring)."""
    data, pos = read_toml(path, "clip")
    return _clip(data, pos, character)


def _is_number(x: object) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool)


def parse_clip_toml(text: str, path: PathArg = "<clip>",
                    character: Character | None = None) -> Clip:
    """A clip from TOML ``text``; ``path`` names it in messages."""
    return _clip(*loads(text, str(path)), character)


def _clip(data: dict[str, Any], pos: TomlPositions, character: Character | None) -> Clip:
    """A clip from parsed TOML ``data``; ``pos`` locates its keys and values for messages."""
    from facer.facs import LetterTable

    path = pos.path
    unknown = [k for k in data if k not in TOP_KEYS]
    if unknown:
        raise UnknownNameError("clip key", unknown, TOP_KEYS, pos.label((unknown[0],)))
    name = data.get("name", Path(path).stem)
    if not isinstance(name, str):
        raise pos.error(f"name: expected a string, got {excerpt(name)}", ("name",), value=True)
    fps = data.get("fps", 30.0)
    if _is_number(fps):
        fps = to_float(fps, "fps", pos.at(("fps",), value=True))
    if not _is_number(fps) or not (math.isfinite(fps) and fps > 0):
        raise pos.error(f"fps: expected a positive number, got {excerpt(fps)}", ("fps",), value=True)
    trange = data.get("range")
    if trange is not None:
        if not isinstance(trange, list) or len(trange) != 2 or not all(map(_is_number, trange)):
            raise pos.error(f"range: expected [t0, t1] (two numbers), got {excerpt(trange)}",
                            ("range",), value=True)
        trange = [to_float(x, f"range[{k}]", pos.at(("range", k), value=True))
                  for k, x in enumerate(trange)]
        if trange[1] < trange[0]:
            raise pos.error(f"range: expected t0 <= t1, got [{trange[0]}, {trange[1]}]",
                            ("range",), value=True)
    loop = data.get("loop", False)
    if not isinstance(loop, bool):
        raise pos.error(f"loop: expected true or false, got {excerpt(loop)}", ("loop",), value=True)
    method = data.get("emotion_method")
    if method is not None and not isinstance(method, str):
        raise pos.error(f"emotion_method: expected a string, got {excerpt(method)}",
                        ("emotion_method",), value=True)
    default_tangent = _tangent_word(data.get("tangents", "smooth"), pos, ("tangents",))
    letters_data = data.get("letters", {})
    if not isinstance(letters_data, dict):
        raise pos.error(f"letters: expected a table like {{ C = 0.6 }}, got {excerpt(letters_data)}",
                        ("letters",), value=True)
    try:
        letters = LetterTable(letters_data)
    except (KeyError, TypeError, ValueError) as err:
        message = err.args[0] if err.args else str(err)
        raise pos.error(f"letters: {message}", ("letters",), value=True) from None

    tables = data.get("channel", [])
    if not isinstance(tables, list) or not all(isinstance(t, dict) for t in tables):
        raise pos.error("channel: expected [[channel]] tables", ("channel",))
    channels = [_channel(t, i, pos, default_tangent, letters) for i, t in enumerate(tables)]
    presets = [c for c in channels if c.kind == "preset"]
    if presets and character is None:           # with a character, binding checks them
        from facer.emotion import load_presets

        known = sorted(load_presets())
        unknown = [c for c in presets if c.name not in known]
        if unknown:
            raise UnknownNameError("emotion preset", [c.name for c in unknown], known,
                                   unknown[0].where)
    try:
        clip = Clip(channels, fps=float(fps), range=trange, loop=loop, name=name,
                    emotion_method=method, source=path)
        if character is not None:
            clip.bind(character)
    except ClipError as err:
        if err.where is None:    # about the clip as a whole (its fps, range, frame count)
            key = next((k for k in ("range", "fps", "channel") if k in data), None)
            line, col = pos.find((key,), value=True) if key else (1, 1)
            raise FormatError(err.message, path, line, col) from None
        raise _located(err) from None
    return clip


def _located(err: ClipError) -> FormatError:
    """A :class:`ClipError` as a FormatError at its channel's file:line:col."""
    if err.where:
        parts = err.where.rsplit(":", 2)
        if len(parts) == 3 and parts[1].isdigit() and parts[2].isdigit():
            return FormatError(err.message, parts[0], int(parts[1]), int(parts[2]))
        return FormatError(err.message, err.where)
    return FormatError(err.message)


def _tangent_word(value: Any, pos: TomlPositions, keypath: tuple) -> str | float:
    if isinstance(value, str):
        word = value.strip().lower()
        if word in TANGENT_RULES:
            return word
        raise UnknownNameError("tangent rule", [value], [*TANGENT_RULES, "a number"],
                               pos.label(keypath, value=True))
    if _is_number(value):
        return to_float(value, "tangent", pos.at(keypath, value=True))
    raise pos.error(f"expected a tangent ({', '.join(TANGENT_RULES)} or a number), got "
                    f"{excerpt(value)}", keypath, value=True)


def _channel(table: Mapping[str, Any], i: int, pos: TomlPositions, default_tangent: str | float,
             letters) -> ClipChannel:
    here = ("channel", i)
    unknown = [k for k in table if k not in CHANNEL_KEYS]
    if unknown:
        raise UnknownNameError("channel key", unknown, CHANNEL_KEYS,
                               pos.label((*here, unknown[0])))
    if "target" not in table:
        raise pos.error("[[channel]]: expected a 'target' (a DOF, an AU key, valence, arousal "
                        "or preset:<name>), got none", here)
    target = table["target"]
    if not isinstance(target, str) or not target.strip():
        raise pos.error(f"target: expected a name, got {excerpt(target)}", (*here, "target"), value=True)
    try:
        kind, _ = target_kind(target)
    except FacerError as err:
        raise pos.error(str(err), (*here, "target"), value=True) from None
    extrap = table.get("extrapolate", "constant")
    if isinstance(extrap, str):
        extrap = [extrap, extrap]
        ex_paths = [(*here, "extrapolate")] * 2
    elif isinstance(extrap, list) and len(extrap) == 2:
        ex_paths = [(*here, "extrapolate", 0), (*here, "extrapolate", 1)]
    else:
        raise pos.error(f"extrapolate: expected a mode or [before, after], got {excerpt(extrap)}",
                        (*here, "extrapolate"), value=True)
    for mode, p in zip(extrap, ex_paths):
        if not isinstance(mode, str) or mode.strip().lower() not in EXTRAPOLATION_MODES:
            raise UnknownNameError("extrapolation mode", [str(mode)], EXTRAPOLATION_MODES,
                                   pos.label(p, value=True))
    tangent = _tangent_word(table.get("tangents", default_tangent), pos, (*here, "tangents"))
    keys_data = table.get("keys", [])
    if not isinstance(keys_data, list):
        raise pos.error(f"keys: expected an array of [time, value, ...] arrays, got "
                        f"{type(keys_data).__name__}", (*here, "keys"), value=True)
    keys = []
    for k, item in enumerate(keys_data):
        kp = (*here, "keys", k)
        if not isinstance(item, list) or not 2 <= len(item) <= 4:
            raise pos.error(f"key {k}: expected [time, value], [time, value, tangent] or "
                            f"[time, value, tangent_in, tangent_out], got {excerpt(item)}", kp, value=True)
        t, v = item[0], item[1]
        if not _is_number(t):
            raise pos.error(f"key {k}: expected a number (time), got {excerpt(t)}", (*kp, 0), value=True)
        t = to_float(t, f"key {k}: time", pos.at((*kp, 0), value=True))
        if isinstance(v, str):
            if kind != "au":
                raise pos.error(f"key {k}: intensity letters are for AU channels; channel "
                                f"{excerpt(target)} needs a number, got {excerpt(v)}", (*kp, 1), value=True)
            letter = v.strip().upper()
            if letter not in letters:
                raise pos.error(f"key {k}: expected an intensity letter A-E or a number, got "
                                f"{excerpt(v)}; letters: {letters.describe()}", (*kp, 1), value=True)
            v = letters[letter]
        elif not _is_number(v):
            raise pos.error(f"key {k}: expected a number (value), got {excerpt(v)}", (*kp, 1), value=True)
        else:
            v = to_float(v, f"key {k}: value", pos.at((*kp, 1), value=True))
        tin = _tangent_word(item[2], pos, (*kp, 2)) if len(item) > 2 else tangent
        tout = _tangent_word(item[3], pos, (*kp, 3)) if len(item) > 3 else tin
        try:
            keys.append(Key(float(t), float(v), tin, tout))
        except ChannelKeyError as err:
            field = _KEY_FIELDS.index(err.field) if err.field in _KEY_FIELDS else 0
            raise pos.error(f"key {k}: {err.message}", (*kp, min(field, len(item) - 1)),
                            value=True) from None
    try:
        ch = Channel(keys, (extrap[0].strip().lower(), extrap[1].strip().lower()), name=target)
    except ChannelKeyError as err:
        k = err.index if err.index is not None else 0
        field = _KEY_FIELDS.index(err.field) if err.field in _KEY_FIELDS else 0
        item = keys_data[k] if k < len(keys_data) else []
        raise pos.error(f"channel {excerpt(target)}: {err.message}",
                        (*here, "keys", k, min(field, max(len(item) - 1, 0))), value=True) from None
    try:
        return ClipChannel(target, ch, pos.label((*here, "target"), value=True))
    except FacerError as err:
        if pos.path in str(err):
            raise
        raise pos.error(str(err), (*here, "target"), value=True) from None


# ------------------------------------------------------------------------------------------
# TOML out
# ------------------------------------------------------------------------------------------

def _toml(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return json.dumps(value, ensure_ascii=False)
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if not math.isfinite(value):
            raise FormatError(f"cannot write the non-finite number {value} to a TOML clip")
        text = repr(value)
        return text if any(c in text for c in ".en") else text + ".0"
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml(v) for v in value) + "]"
    raise TypeError(f"cannot write {type(value).__name__} to a TOML clip")


def clip_to_toml(clip: Clip) -> str:
    """The clip as TOML text in the schema of this module (letters written as numbers)."""
    out = [f"# facer clip: {clip.name or 'unnamed'} (schema: facer.io.clips)"]
    out.append(f"name = {_toml(clip.name)}")
    out.append(f"fps = {_toml(clip.fps)}")
    out.append(f"range = {_toml(list(clip.range))}")
    out.append(f"loop = {_toml(clip.loop)}")
    if clip.emotion_method:
        out.append(f"emotion_method = {_toml(clip.emotion_method)}")
    for c in clip.channels:
        ch = c.channel
        out += ["", "[[channel]]", f"target = {_toml(c.target)}"]
        before, after = ch.extrapolate
        out.append(f"extrapolate = {_toml(before if before == after else [before, after])}")
        if not len(ch):
            out.append("keys = []")
            continue
        out.append("keys = [")
        for key in ch.keys:
            out.append(f"  {_toml([key.time, key.value, key.tangent_in, key.tangent_out])},")
        out.append("]")
    return "\n".join(out) + "\n"


def save_clip(clip: Clip, path: PathArg) -> None:
    """Write ``clip`` as a TOML clip, atomically; the text is read back before it replaces
    ``path``."""
    text = clip_to_toml(clip)
    with atomic_path(path) as tmp:
        tmp.write_text(text, encoding="utf-8")
        parse_clip_toml(tmp.read_text(encoding="utf-8"), path)
