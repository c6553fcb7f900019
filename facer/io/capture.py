"""Captured facial performances as clips: OpenFace 2.x / 1.x, Py-Feat and Live Link Face CSV.

Every reader returns a :class:`~facer.clip.Clip` of AU channels (keys ``AU1`` ... as
:mod:`facer.facs` spells them, intensities 0..1), one key per usable row with ``linear``
tangents, so a capture replays on any character with an AU map. Clip time is the capture's
time minus the time of its first usable row: the clip starts at 0. The clip's fps is the
capture rate, rows per second over the whole file, ``(n − 1) / (t_last − t_first)`` (snapped to
24, 25, 30, 50, 60 or 120 when within 1%, as 3-decimal timestamps need).

Formats (recognised from the header by :func:`sniff`):

* **OpenFace 2.x** FeatureExtraction: ``frame, face_id, timestamp, confidence, success, ...,
  AU01_r ... AU45_r, AU01_c ...``; header names carry a leading space (``" AU01_r"``), which
  is stripped. Intensities ``AUxx_r`` are 0..5 and become ``value / 5``. The presence columns
  ``AUxx_c`` are not used. With several faces (FaceLandmarkVidMulti), the rows of one
  ``face_id`` are read (``face_id=None``: the smallest id present).
* **OpenFace 1.x**: the same without ``face_id`` (``frame, timestamp, confidence, success,
  ...``).
* **Py-Feat** (``Fex`` CSV): AU columns ``AU01 ...`` already 0..1. Time is the
  ``approx_time`` column when present (seconds, or ``[HH:]MM:SS[.ff]``), else
  ``frame / fps`` (``fps`` argument, default 30). Rows whose AU values are empty (no face) are
  unusable; with several faces in a frame the row with the highest ``FaceScore`` is used.
* **Live Link Face** (ARKit): ``Timecode, BlendShapeCount, <52 ARKit curves>, HeadYaw,
  HeadPitch, HeadRoll, LeftEyeYaw, ...``. Curve names are matched case-insensitively to the
  ARKit names (:func:`facer.io.arkit.arkit_name`) and mapped through ``presets/au/arkit52.toml``
  by that file's rule, ``AU = Σ gain · w / Σ gain`` over the curves that list the AU (AU61 is
  the mean of ``eyeLookOutLeft`` and ``eyeLookInRight``). ``Timecode`` is
  ``HH:MM:SS:FF[.sub]``, ``t = 3600·HH + 60·MM + SS + (FF + sub) / rate`` with ``rate`` the
  ``timecode_fps`` argument or, by default, the smallest of 24, 25, 30, 50, 60 above every
  ``FF`` in the file (exact for takes longer than a second, whose frames run up to rate − 1).

  Head rotation becomes the head AUs. The angles are right-handed about the face's axes
  (ARKit's face space is facer's: +x the subject's left, +y up, +z forward), so yaw > 0 turns
  the head to the subject's left (AU51; < 0 AU52), pitch > 0 tips it down (AU54; < 0 AU53),
  roll > 0 tilts it to the subject's right (AU56; < 0 AU55). ``rotation_signs`` flips any of
  the three for a capture that differs; ``rotation_units`` is ``"radians"`` (default) or
  ``"degrees"``. Intensity = angle / full-scale angle: with a character, the angle its AU
  map gives that AU at intensity 1 (the sum of its joint gains, e.g. neck + head), so the
  head turns by the captured angle; without one, :data:`NOMINAL_FULL_SCALE`. The eye
  rotation columns are not used: the ``eyeLook*`` curves carry the same gaze and become
  AU61-64 through the table (using both would count the gaze twice).

Unusable rows (OpenFace ``success == 0``, Py-Feat rows without a face): ``gaps="bridge"``
(default) leaves them out, so each channel runs linearly from the last good row to the next
one; ``gaps="hold"`` holds the last good value through the gap and steps to the next good
value when the face is found again. Before the first and after the last good row the channels
hold their end values. A file with no usable row is refused.

With a ``character`` (:func:`load_capture`), AUs its AU map cannot serve are left out with one
:class:`CaptureWarning` naming them; without one, every AU column becomes a channel.

Errors are :class:`~facer.errors.FormatError` with ``file:line:col``.
"""

from __future__ import annotations

import math
import re
import warnings
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from os import PathLike
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from facer.channel import Channel, ChannelKeyError
from facer.clip import Clip, ClipChannel, ClipError
from facer.errors import FormatError, excerpt
from facer.io.text import read_text
from facer.numbers import MAX_MAGNITUDE, is_float_text

if TYPE_CHECKING:  # pragma: no cover
    from facer.character import Character

__all__ = [
    "CaptureWarning",
    "FORMATS",
    "NOMINAL_FULL_SCALE",
    "sniff",
    "read_openface",
    "read_pyfeat",
    "read_livelink",
    "load_capture",
    "timecode_seconds",
]

PathArg = str | PathLike[str]

FORMATS = ("openface2", "openface1", "pyfeat", "livelink")

#: Full-scale angles (radians) of the head AUs, used for Live Link head rotation when no
#: character gives its own: yaw 45°, pitch 30°, roll 30°.
NOMINAL_FULL_SCALE = {51: math.radians(45), 52: math.radians(45), 53: math.radians(30),
                      54: math.radians(30), 55: math.radians(30), 56: math.radians(30)}

_STANDARD_RATES = (24.0, 25.0, 30.0, 50.0, 60.0, 120.0)
_TIMECODE_RATES = (24, 25, 30, 50, 60)
_OPENFACE_AU = re.compile(r"AU([0-9]{1,3})_r")   # ASCII digits; AU numbers < 1000
_PYFEAT_AU = re.compile(r"AU([0-9]{1,3})")


class CaptureWarning(UserWarning):
    """Part of a capture is not used (AUs a character cannot show, ignored columns)."""


# ------------------------------------------------------------------------------------------
# CSV text
# ------------------------------------------------------------------------------------------

@dataclass
class _Table:
    """The columns of a capture CSV that a reader uses.

    Only the kept columns' fields are held per row (an OpenFace file has over 700 columns, a
    reader uses about 30); the file's lines stay, so an error's column is found in the line
    as written.
    """

    path: str
    names: list[str]          # kept header names, stripped
    cols: list[int]           # 1-based column of each kept name in the header line
    rows: list[list[str | None]]  # per data row, its kept fields (None: the row is too short)
    lines: list[int]          # 1-based file line of each row
    fields: list[int]         # 0-based field of each kept name in the file's rows
    source: list[str]         # the file's lines, as read
    header: list[str]         # every header name, stripped

    @property
    def width(self) -> int:
        """Fields of the header."""
        return len(self.header)

    def column(self, name: str) -> int | None:
        try:
            return self.names.index(name)
        except ValueError:
            return None

    def subset(self, rows: Sequence[int] | np.ndarray) -> _Table:
        """The table of rows ``rows`` (indices into :attr:`rows`), in that order."""
        return _Table(self.path, self.names, self.cols, [self.rows[r] for r in rows],
                      [self.lines[r] for r in rows], self.fields, self.source, self.header)

    def field(self, r: int, index: int) -> str:
        """Field ``index`` of row ``r``; a row too short for it raises a located error."""
        text = self.rows[r][index]
        if text is None:
            got = self.source[self.lines[r] - 1].count(",") + 1
            raise FormatError(f"expected {self.width} fields, got {got}", self.path,
                              self.lines[r])
        return text

    def numbers(self, index: int, what: str, allow_empty: bool = False) -> np.ndarray:
        """(rows,) float64 of column ``index``; empty fields are NaN if allowed."""
        out = np.empty(len(self.rows))
        for r in range(len(self.rows)):
            text = self.field(r, index).strip()
            if not text and allow_empty:
                out[r] = math.nan
                continue
            if not is_float_text(text):
                finite = "" if text.lower().lstrip("+-") not in ("nan", "inf", "infinity") \
                    else "finite "
                raise FormatError(f"expected a {finite}number in column "
                                  f"{excerpt(self.names[index])} ({what}), got {excerpt(text)}",
                                  self.path, self.lines[r], self.col(r, index))
            out[r] = float(text)
            if not abs(out[r]) <= MAX_MAGNITUDE:
                raise FormatError(f"expected a finite number of magnitude at most "
                                  f"{MAX_MAGNITUDE:g} in column {excerpt(self.names[index])},"
                                  f" got {excerpt(text)}", self.path, self.lines[r],
                                  self.col(r, index))
        return out

    def col(self, r: int, index: int) -> int:
        """1-based column, in its line, of the first non-blank character of row ``r``'s
        field ``index``."""
        row = self.source[self.lines[r] - 1].split(",")
        j = self.fields[index]
        field = row[j] if j < len(row) else ""
        return 1 + sum(len(f) + 1 for f in row[:j]) + len(field) - len(field.lstrip())

    def where(self, index: int) -> str:
        return f"{self.path}:1:{self.cols[index]}"


def _read_table(path: PathArg, keep: Callable[[str], bool] | None = None) -> _Table:
    """The capture CSV at ``path``, keeping the columns whose stripped header name ``keep``
    accepts (None: every column)."""
    path = Path(path)
    lines = read_text(path, "capture CSV", fallback=None).splitlines()
    if not lines or not lines[0].strip():
        raise FormatError("expected a header line of column names, got an empty line", path, 1)
    header = lines[0].split(",")
    starts, c = [], 1
    for field in header:
        starts.append(c + len(field) - len(field.lstrip()))
        c += len(field) + 1
    names = [h.strip() for h in header]
    fields = [j for j, name in enumerate(names) if keep is None or keep(name)]
    rows, numbers = [], []
    for i, line in enumerate(lines[1:], start=2):
        if not line.strip():
            continue
        numbers.append(i)
        if not fields:                  # the header alone is wanted (sniffing the format)
            rows.append([])
            continue
        row = line.split(",")
        if len(row) >= len(header):
            rows.append([row[j] for j in fields])
        else:
            rows.append([row[j] if j < len(row) else None for j in fields])
    if not rows:
        raise FormatError("expected data rows after the header, got none", path, 1)
    return _Table(str(path), [names[j] for j in fields], [starts[j] for j in fields], rows,
                  numbers, fields, lines, names)


def _openface_column(name: str) -> bool:
    """The OpenFace columns a reader uses (not the landmarks and shape parameters)."""
    return (name in ("frame", "face_id", "timestamp", "confidence", "success")
            or name.startswith(("pose_", "gaze_angle_")) or bool(_OPENFACE_AU.fullmatch(name)))


def _pyfeat_column(name: str) -> bool:
    """The Py-Feat columns a reader uses (not the landmarks, emotions and boxes)."""
    return (name in ("frame", "approx_time", "FaceScore", "Pitch", "Yaw", "Roll")
            or bool(_PYFEAT_AU.fullmatch(name)))


def sniff(names: Sequence[str]) -> str | None:
    """The capture format of a header (stripped names), or None."""
    names = [n.strip() for n in names]
    lower = {n.lower() for n in names}
    if names and names[0].lower() == "timecode" and "blendshapecount" in lower:
        return "livelink"
    if any(_OPENFACE_AU.fullmatch(n) for n in names) and "success" in lower:
        return "openface2" if "face_id" in lower else "openface1"
    if any(_PYFEAT_AU.fullmatch(n) for n in names):
        return "pyfeat"
    return None


# ------------------------------------------------------------------------------------------
# Shared: samples -> clip
# ------------------------------------------------------------------------------------------

def _fps(times: np.ndarray) -> float:
    """Rows per second over all rows (see the module docstring)."""
    span = float(times[-1] - times[0]) if len(times) > 1 else 0.0
    if span <= 0.0:
        return 30.0
    fps = (len(times) - 1) / span
    for rate in _STANDARD_RATES:
        if abs(fps - rate) <= 0.01 * rate:
            return rate
    return round(fps, 3)


def _check_times(table: _Table, times: np.ndarray, what: str) -> None:
    bad = np.flatnonzero(np.diff(times) <= 0)
    if bad.size:
        r = int(bad[0]) + 1
        raise FormatError(f"expected {what} to increase, got {times[r]:g} after "
                          f"{times[r - 1]:g}", table.path, table.lines[r])


def _clip(table: _Table, times: np.ndarray, good: np.ndarray,
          channels: Mapping[str, tuple[np.ndarray, int]], gaps: str, name: str) -> Clip:
    """AU channels from per-row samples; ``good`` (rows,) marks the usable rows."""
    if gaps not in ("bridge", "hold"):
        raise ValueError(f"gaps: expected 'bridge' or 'hold', got {excerpt(gaps)}")
    if not good.any():
        raise FormatError("expected at least one row with a tracked face, got none",
                          table.path, table.lines[0])
    keep = np.flatnonzero(good)
    t = times[keep] - times[keep[0]]
    # a gap follows key k when the next usable row is not the next row
    gap_after = np.diff(keep) > 1
    tan_out: list[str] | str = "linear"
    if gaps == "hold" and gap_after.any():
        tan_out = ["step" if g else "linear" for g in gap_after] + ["linear"]
    out = []
    for key, (values, col) in channels.items():
        try:
            ch = Channel.from_arrays(t, values[keep], "linear", tan_out, "constant", name=key)
        except ChannelKeyError as err:          # a row's time or value out of range
            k = keep[err.index] if err.index is not None and err.index < len(keep) else keep[0]
            raise FormatError(f"column {excerpt(table.names[col])}: {err.message}", table.path,
                              table.lines[k]) from None
        out.append(ClipChannel(key, ch, table.where(col)))
    try:
        return Clip(out, fps=_fps(times), range=(0.0, float(t[-1])), loop=False, name=name,
                    source=table.path)
    except ClipError as err:                    # the rate or length of the whole capture
        raise FormatError(f"capture: {err.message}", table.path, table.lines[-1]) from None


# ------------------------------------------------------------------------------------------
# OpenFace
# ------------------------------------------------------------------------------------------

def read_openface(path: PathArg, face_id: int | None = None, gaps: str = "bridge", *,
                  pose: bool = True, gaze: bool = True, translation: bool = False,
                  full_scale: Mapping[int, float] | None = None, root: str = "root",
                  translation_scale: float = 0.1) -> Clip:
    """An OpenFace 2.x or 1.x FeatureExtraction CSV as a clip of AU channels.

    pose, gaze : play ``pose_Rx/Ry/Rz`` as AU51-56 and ``gaze_angle_x/y`` as AU61-64
        (:mod:`facer.io.headpose`); translation : ``pose_Tx/Ty/Tz`` to ``<root>.tx|ty|tz``
        (else ``pose_Tz`` to AU57/58); full_scale : {AU: radians at intensity 1}.
    """
    table = _read_table(path, _openface_column)
    fmt = sniff(table.header)
    if fmt not in ("openface2", "openface1"):
        raise FormatError("expected an OpenFace CSV (columns 'success', 'timestamp' and "
                          "'AUxx_r'), got other columns", table.path, 1)
    for need in ("timestamp", "success"):
        if table.column(need) is None:
            raise FormatError(f"expected a column {need!r} in the OpenFace header",
                              table.path, 1)
    if fmt == "openface2":
        ids = table.numbers(table.column("face_id"), "face id")
        pick = float(ids.min()) if face_id is None else float(face_id)
        mine = ids == pick
        if not mine.any():
            raise FormatError(f"no rows for face_id {face_id}; the file has faces "
                              f"{sorted({int(i) for i in ids})}", table.path, 1)
        if not mine.all():
            table = table.subset(np.flatnonzero(mine))
    times = table.numbers(table.column("timestamp"), "seconds")
    _check_times(table, times, "timestamps")
    good = table.numbers(table.column("success"), "0 or 1") != 0
    channels = {}
    for i, name in enumerate(table.names):
        m = _OPENFACE_AU.fullmatch(name)
        if m:
            channels[f"AU{int(m.group(1))}"] = (table.numbers(i, "intensity 0..5") / 5.0, i)
    channels.update(_head_channels(table, good, ("pose_Rx", "pose_Ry", "pose_Rz"), 1.0,
                                   pose, gaze, translation, full_scale, root,
                                   translation_scale))
    return _clip(table, times, good, channels, gaps, Path(path).stem)


def _head_channels(table: _Table, good: np.ndarray, rotation: tuple[str, str, str],
                   to_radians: float, pose: bool, gaze: bool, translation: bool,
                   full_scale: Mapping[int, float] | None, root: str,
                   translation_scale: float) -> dict[str, tuple[np.ndarray, int]]:
    """Head pose, gaze and position columns -> channels (:mod:`facer.io.headpose`)."""
    from facer.io import headpose

    scale = dict(headpose.NOMINAL_FULL_SCALE)
    scale.update(full_scale or {})
    out: dict[str, tuple[np.ndarray, int]] = {}

    def columns(names):
        idx = [table.column(n) for n in names]
        if any(i is None for i in idx):
            return None
        unit = "degrees" if to_radians != 1.0 else "radians"
        what = "millimetres" if names[0].startswith("pose_T") else unit
        values = np.stack([np.nan_to_num(table.numbers(i, what, allow_empty=True))
                           for i in idx], 1)
        return values, idx[0]

    head = None
    rot = columns(rotation)
    if rot is not None and pose:
        head = headpose.camera_rotation_to_face(rot[0] * to_radians)
        for key, v in headpose.head_aus(head, scale).items():
            out[key] = (v, rot[1])
    g = columns(("gaze_angle_x", "gaze_angle_y"))
    if g is not None and gaze:
        for key, v in headpose.gaze_aus(g[0][:, 0], g[0][:, 1], scale, head).items():
            out[key] = (v, g[1])
    t = columns(("pose_Tx", "pose_Ty", "pose_Tz"))
    if t is not None and translation:
        for key, v in headpose.translation_dofs(t[0], good, root, translation_scale).items():
            out[key] = (v, t[1])
    elif t is not None and pose:
        for key, v in headpose.forward_aus(t[0][:, 2], good).items():
            out[key] = (v, t[1] + 2)
    return out


# ------------------------------------------------------------------------------------------
# Py-Feat
# ------------------------------------------------------------------------------------------

def _clock_seconds(text: str) -> float:
    parts = text.strip().split(":")
    if not 1 <= len(parts) <= 3:
        raise ValueError(text)
    seconds = 0.0
    for p in parts:
        if not is_float_text(p):
            raise ValueError(text)
        seconds = 60.0 * seconds + float(p)
    if not abs(seconds) <= MAX_MAGNITUDE:      # NaN and inf fail too
        raise ValueError(text)
    return seconds


def read_pyfeat(path: PathArg, fps: float = 30.0, gaps: str = "bridge", *,
                pose: bool = True, full_scale: Mapping[int, float] | None = None,
                **_ignored) -> Clip:
    """A Py-Feat CSV as a clip of AU channels (AU columns 0..1); with ``pose``, the
    ``Pitch, Yaw, Roll`` columns (degrees) as AU51-56 (:mod:`facer.io.headpose`). Py-Feat
    writes no gaze or head position, so ``gaze`` and ``translation`` have nothing to play."""
    table = _read_table(path, _pyfeat_column)
    au_cols = [(i, f"AU{int(m.group(1))}") for i, n in enumerate(table.names)
               if (m := _PYFEAT_AU.fullmatch(n))]
    if not au_cols:
        raise FormatError("expected Py-Feat AU columns (AU01, AU02, ...), got none",
                          table.path, 1)
    values = {key: table.numbers(i, "AU value 0..1", allow_empty=True) for i, key in au_cols}
    good = np.all([np.isfinite(v) for v in values.values()], axis=0)
    t_col, f_col = table.column("approx_time"), table.column("frame")
    if t_col is not None:
        times = np.empty(len(table.rows))
        for r in range(len(table.rows)):
            text = table.field(r, t_col)
            try:
                times[r] = _clock_seconds(text)
            except ValueError:
                raise FormatError(f"expected a time (seconds or MM:SS.ff) in 'approx_time', "
                                  f"got {excerpt(text)}", table.path, table.lines[r],
                                  table.col(r, t_col)) from None
    elif f_col is not None:
        if not (math.isfinite(fps) and fps > 0):
            raise FormatError(f"fps: expected a positive number to time the 'frame' column, "
                              f"got {excerpt(fps)}", table.path, 1, table.cols[f_col])
        times = table.numbers(f_col, "frame number") / fps
    else:
        raise FormatError("expected a 'frame' or 'approx_time' column in the Py-Feat CSV",
                          table.path, 1)
    # one row per frame: the best-scored face
    score_col = table.column("FaceScore")
    score = (table.numbers(score_col, "face score", allow_empty=True) if score_col is not None
             else np.zeros(len(times)))
    score = np.where(good & np.isfinite(score), score, -np.inf)
    order = np.lexsort((-score, times))
    first = np.concatenate([[True], np.diff(times[order]) != 0])
    rows = order[first]
    table = table.subset(rows)
    times, good = times[rows], good[rows]
    channels = {key: (np.nan_to_num(values[key][rows]), i) for i, key in au_cols}
    channels.update(_head_channels(table, good, ("Pitch", "Yaw", "Roll"), math.pi / 180.0,
                                   pose, False, False, full_scale, "root", 0.1))
    return _clip(table, times, good, channels, gaps, Path(path).stem)


# ------------------------------------------------------------------------------------------
# Live Link Face
# ------------------------------------------------------------------------------------------

_TIMECODE = re.compile(r"\s*([0-9]{1,9}):([0-9]{1,2}):([0-9]{1,2})[:;.]"
                       r"([0-9]{1,9}(?:\.[0-9]{1,9})?)\s*")  # ASCII digits, bounded


def timecode_seconds(codes: Sequence[str], rate: float | None = None,
                     where: tuple[str, Sequence[int]] | None = None) -> np.ndarray:
    """(n,) seconds of ``HH:MM:SS:FF[.sub]`` timecodes (rate: see the module docstring)."""
    parts = np.empty((len(codes), 4))
    for i, code in enumerate(codes):
        m = _TIMECODE.fullmatch(code)
        if m is None:
            path, lines = where if where else (None, [None] * len(codes))
            raise FormatError(f"expected a timecode HH:MM:SS:FF[.sub], got {excerpt(code)}",
                              path, lines[i], 1)
        parts[i] = [float(g) for g in m.groups()]
    if rate is None:
        top = float(parts[:, 3].max()) if len(parts) else 0.0
        rate = next((r for r in _TIMECODE_RATES if r > math.floor(top)), None)
        if rate is None:
            path, lines = where if where else (None, [None] * len(codes))
            i = int(np.argmax(parts[:, 3]))
            raise FormatError(f"timecode frames reach {top:g}, more than any standard rate "
                              f"({', '.join(map(str, _TIMECODE_RATES))}); give timecode_fps",
                              path, lines[i], 1)
    return parts[:, 0] * 3600 + parts[:, 1] * 60 + parts[:, 2] + parts[:, 3] / rate


def read_livelink(path: PathArg, table: Mapping[str, Mapping[str, float]] | None = None,
                  timecode_fps: float | None = None, rotation_units: str = "radians",
                  rotation_signs: Sequence[float] = (1.0, 1.0, 1.0),
                  full_scale: Mapping[int, float] | None = None) -> Clip:
    """A Live Link Face CSV as a clip of AU channels (see the module docstring).

    table : ARKit shape -> {AU key: gain} (default ``presets/au/arkit52.toml``).
    full_scale : {head AU number: radians at intensity 1} (default
        :data:`NOMINAL_FULL_SCALE`; :func:`load_capture` passes the character's).
    """
    from facer.io.arkit import arkit_name, load_arkit_table

    data = _read_table(path)
    if sniff(data.header) != "livelink":
        raise FormatError("expected a Live Link Face CSV (first columns Timecode, "
                          "BlendShapeCount), got other columns", data.path, 1)
    if rotation_units not in ("radians", "degrees"):
        raise ValueError(f"rotation_units: expected 'radians' or 'degrees', got "
                         f"{excerpt(rotation_units)}")
    table = load_arkit_table() if table is None else table
    times = timecode_seconds([data.field(r, 0) for r in range(len(data.rows))], timecode_fps,
                             (data.path, data.lines))
    _check_times(data, times, "timecodes")
    # AU = Σ gain · w / Σ gain over the curves present that list the AU
    num: dict[str, np.ndarray] = {}
    den: dict[str, float] = {}
    first_col: dict[str, int] = {}
    rotations = {}
    for i, name in enumerate(data.names[2:], start=2):
        low = name.lower()
        if low in ("headyaw", "headpitch", "headroll"):
            rotations[low] = (data.numbers(i, "radians" if rotation_units == "radians"
                                           else "degrees"), i)
            continue
        hit = arkit_name(name)
        if hit is None or hit[1] is not None:
            continue
        w = data.numbers(i, "blendshape weight 0..1")
        for au, gain in table.get(hit[0], {}).items():
            num[au] = num.get(au, 0.0) + gain * w
            den[au] = den.get(au, 0.0) + gain
            first_col.setdefault(au, i)
    channels = {au: (num[au] / den[au], first_col[au]) for au in
                sorted(num, key=lambda k: (int(re.sub(r"\D", "", k)), k)) if den[au] != 0}
    scale = dict(NOMINAL_FULL_SCALE)
    scale.update(full_scale or {})
    to_rad = 1.0 if rotation_units == "radians" else math.pi / 180.0
    signs = [float(s) for s in rotation_signs]
    if len(signs) != 3:
        raise ValueError(f"rotation_signs: expected 3 numbers (yaw, pitch, roll), got {signs}")
    # (column, AU for a positive angle, AU for a negative angle, sign)
    for column, pos, neg, sign in (("headyaw", 51, 52, signs[0]),
                                   ("headpitch", 54, 53, signs[1]),
                                   ("headroll", 56, 55, signs[2])):
        if column not in rotations:
            continue
        angle, col = rotations[column]
        angle = angle * to_rad * sign
        channels[f"AU{pos}"] = (np.maximum(angle, 0.0) / scale[pos], col)
        channels[f"AU{neg}"] = (np.maximum(-angle, 0.0) / scale[neg], col)
    good = np.ones(len(times), bool)
    return _clip(data, times, good, channels, "bridge", Path(path).stem)


# ------------------------------------------------------------------------------------------
# Dispatch
# ------------------------------------------------------------------------------------------

def _head_full_scale(character: Character) -> dict[int, float]:
    """{head or eye AU: radians at intensity 1} from a character's AU map
    (:func:`facer.io.headpose.full_scale_of`)."""
    from facer.io.headpose import full_scale_of

    return full_scale_of(character)


def load_capture(path: PathArg, character: Character | None = None, *,
                 format: str | None = None, **options) -> Clip:
    """Read any capture format (sniffed from the header unless ``format`` is given).

    ``options`` go to the reader (``face_id``, ``gaps``, ``fps``, ``timecode_fps``,
    ``rotation_units``, ``rotation_signs``, ``table``). With a ``character``, Live Link head
    rotation uses its AU map's full-scale angles, and AUs its map cannot serve are left out
    with a :class:`CaptureWarning`.
    """
    if format is None:
        format = sniff(_read_table(path, keep=lambda name: False).header)
        if format is None:
            raise FormatError("not a capture CSV this reader knows (OpenFace 2.x/1.x, "
                              "Py-Feat, Live Link Face): no AUxx_r, AUxx or Timecode/"
                              "BlendShapeCount columns", path, 1)
    if format not in FORMATS:
        from facer.errors import UnknownNameError

        raise UnknownNameError("capture format", [format], FORMATS)
    if character is not None and "full_scale" not in options:
        options["full_scale"] = _head_full_scale(character)
    if format in ("openface2", "openface1"):
        if character is not None and character.skeleton is not None:
            options.setdefault("root", character.skeleton.names[0])
        clip = read_openface(path, **options)
    elif format == "pyfeat":
        clip = read_pyfeat(path, **options)
    else:
        for key in ("pose", "gaze", "translation"):
            options.pop(key, None)
        clip = read_livelink(path, **options)
    if character is None:
        return clip
    if character.au_map is None:
        raise FormatError(f"a capture drives AUs; character {character.name!r} has no AU map",
                          path)
    playable = {c.name for c in clip.channels
                if c.name in character.au_map or c.name in character.dofs}
    served = [c for c in clip.channels if c.name in playable]
    dropped = [c.name for c in clip.channels if c.name not in playable]
    if dropped:
        warnings.warn(f"{path}: character {character.name!r} has no AU map entry for "
                      f"{', '.join(dropped)}; those channels are left out",
                      CaptureWarning, stacklevel=2)
    return Clip(served, fps=clip.fps, range=clip.range, loop=clip.loop, name=clip.name,
                source=clip.source)
