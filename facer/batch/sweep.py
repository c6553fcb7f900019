"""Sweep files: what a batch renders, read from TOML with every error at its file:line:col.

    sweep = load_sweep("stimuli.toml")
    sweep.kind, sweep.size, sweep.axes["expression"], sweep.sample

Schema (every key but ``name`` optional)::

    name = "stimuli"
    kind = "still"            # still | clip
    size = [512, 512]         # width, height in pixels
    fps = 30                  # clips
    duration = 1.0            # clips: seconds a non-clip expression takes to build up
    aa = "ssaa"               # none | fxaa | ssaa (default: ssaa for stills, none for clips)
    resolution = "auto"       # built-in face: skin vertices, or "auto" (matched to the size)
    method = "polar"          # how "at:" points blend presets (polar | barycentric | ...)
    masks = true              # write masks/<id>.png
    png_compression = 1       # zlib level of the pictures, 0..9 (1: 3x faster than 6, +25 %)
    [axes]                    # every combination of the lists (expression, identity, camera)
    expression = ["preset:happiness", "aus:1C+2C+5B+26", "at:0.7,0.3", "clip:clips/smile.toml"]
    identity = ["builtin", "random:1", "old_woman", "age=70,melanin=0.8", "faces/head.glb"]
    camera = ["front", "three-quarter", "20,10"]
    [sample]                  # instead of the product: `count` seeded random items
    count = 1000
    seed = 7
    aus = { AU1 = [0, 1], AU12 = [0, 1] }     # uniform intensities (or `plane`, not both)
    plane = "disc"            # "disc" | "square" | { valence = [lo, hi], arousal = [lo, hi] }
    identity = "random"       # a random identity per item; or a list to choose from, or
                              # { random = 500 }: a pool of 500 random people
    camera = { azimuth = [-40, 40], elevation = [-10, 15] }

Expression specs are the strings the other commands take: ``neutral``,
``preset:NAME[:VARIANT]``, ``aus:CODE`` (a FACS code), ``at:VALENCE,AROUSAL`` and, for clips,
``clip:PATH``. Identity specs: ``builtin`` (the built-in face, the default identity), the
specs ``--identity`` takes (``NAME`` of presets/identities, ``FILE.toml``, ``random:SEED``,
``key=value,...``) or a face file (as ``--face`` takes it); ``[sample]`` also takes ``random``
(a seed per item: :func:`facer.batch.items.random_seed`). Camera
specs: a preset name or ``"AZIMUTH,ELEVATION"`` degrees. Paths are relative to the sweep file.

With ``[sample]``, what the table samples is drawn per item; what it does not sample is drawn
uniformly from the ``[axes]`` list of that field (a list of one fixes it). Item ``i`` takes
row ``i`` of uniforms drawn row by row from ``numpy.random.default_rng(seed)``, so a larger
``count`` keeps the items a smaller one made. Sampled values are rounded (intensities and plane points to 4
decimals, camera angles to 2) and written as spec strings, so every item is a plain spec.
"""

from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass, field
from os import PathLike
from pathlib import Path
from typing import Any

from facer.errors import FacerError, FormatError
from facer.tomlpos import TomlPositions, loads, read_toml

__all__ = ["Sweep", "Sample", "load_sweep", "parse_text", "parse_sweep", "KINDS",
           "EXPRESSION_FORMS", "IDENTITY_FORMS", "identity_of"]

KINDS = ("still", "clip")
EXPRESSION_FORMS = ("neutral", "preset:NAME[:VARIANT]", "aus:CODE", "at:VALENCE,AROUSAL",
                    "clip:PATH")
IDENTITY_FORMS = ("builtin", "NAME (facer identity list)", "FILE.toml (an identity file)",
                  "random:SEED", "key=value,...", "a face file (.glb, .gltf, .skin, a neutral "
                  ".obj or an OBJ folder)", "random ([sample] only)")
PLANE_SHAPES = ("disc", "square")
MAX_POOL = 1_000_000
_TOP = ("name", "kind", "size", "fps", "duration", "aa", "resolution", "method", "masks",
        "png_compression", "axes", "sample")
_AXES = ("expression", "identity", "camera")
_SAMPLE = ("count", "seed", "aus", "plane", "identity", "camera")


@dataclass(frozen=True)
class Sample:
    """The ``[sample]`` table: ``count`` items drawn with ``seed``.

    aus : {AU key: (lo, hi)} uniform intensity ranges, or None.
    plane : ("disc" | "square" | "box", (v_lo, v_hi), (a_lo, a_hi)), or None.
    identity : identity specs to choose from uniformly (``random``: a seeded random
        identity per item), or None.
    identity_pool : ``{ random = N }``: N seeded random people to choose from uniformly
        (:func:`facer.batch.items.pool_seed`), or None.
    camera : ((az_lo, az_hi), (el_lo, el_hi)) degrees, or None.
    """

    count: int
    seed: int
    aus: dict[str, tuple[float, float]] | None = None
    plane: tuple[str, tuple[float, float], tuple[float, float]] | None = None
    identity: tuple[str, ...] | None = None
    identity_pool: int | None = None
    camera: tuple[tuple[float, float], tuple[float, float]] | None = None


@dataclass(frozen=True)
class Sweep:
    """A parsed sweep file (see the module docstring)."""

    name: str
    kind: str
    size: tuple[int, int]
    fps: float
    duration: float
    aa: str
    resolution: int | None           # None: matched to the size
    method: str | None
    masks: bool
    png_compression: int
    axes: dict[str, tuple[str, ...]]
    sample: Sample | None
    base: Path                       # the folder paths are relative to
    path: str | None = None
    sha256: str = ""                 # of the sweep text and every file it names
    data: dict[str, Any] = field(default_factory=dict)  # the TOML as read

    def resolve(self, spec_path: str) -> Path:
        """A path of the sweep (a face or clip file) made absolute."""
        p = Path(spec_path)
        return p if p.is_absolute() else self.base / p


def load_sweep(path: str | PathLike[str]) -> Sweep:
    """Read and validate a sweep file; every problem is a located :class:`FormatError`."""
    data, pos = read_toml(path, "sweep")
    return parse_sweep(data, pos, Path(path).resolve().parent, Path(path).read_bytes())


def parse_text(text: str, base: str | PathLike[str] = ".", name: str = "<sweep>") -> Sweep:
    """A sweep from TOML text (paths relative to ``base``)."""
    data, pos = loads(text, name)
    return parse_sweep(data, pos, Path(base).resolve(), text.encode("utf-8"))


def parse_sweep(data: dict, pos: TomlPositions, base: Path, raw: bytes) -> Sweep:
    """Validate parsed sweep ``data`` (``pos`` locates its keys)."""
    from facer.render.scene import AA_MODES

    _known_keys(data, _TOP, (), pos, "sweep")
    name = data.get("name")
    if not isinstance(name, str) or not name.strip():
        if "name" not in data:
            raise FormatError("expected a 'name = \"...\"' for the sweep", pos.path, 1, 1)
        raise pos.error(f"name: expected a non-empty string, got {name!r}", ("name",), True)
    kind = data.get("kind", "still")
    if kind not in KINDS:
        raise pos.error(f"kind: expected one of {', '.join(KINDS)}, got {kind!r}", ("kind",),
                        True)
    size = data.get("size", [512, 512])
    if (not isinstance(size, list) or len(size) != 2
            or not all(isinstance(v, int) and not isinstance(v, bool) for v in size)
            or not all(16 <= v <= 8192 for v in size)):
        raise pos.error(f"size: expected [width, height], whole numbers in 16..8192, got "
                        f"{size!r}", ("size",), True)
    if kind == "clip" and (size[0] % 16 or size[1] % 16):
        raise pos.error(f"size: clips are mp4, which needs multiples of 16; got {size!r}",
                        ("size",), True)
    fps = _number(data, "fps", 30.0, pos, lo=1e-3)
    duration = _number(data, "duration", 1.0, pos, lo=1e-3)
    aa = data.get("aa", "ssaa" if kind == "still" else "none")
    if aa not in AA_MODES:
        raise pos.error(f"aa: expected one of {', '.join(AA_MODES)}, got {aa!r}", ("aa",), True)
    resolution = data.get("resolution", "auto")
    if resolution == "auto":
        resolution = None
    else:
        from facer.face import MAX_RESOLUTION, MIN_RESOLUTION

        if (isinstance(resolution, bool) or not isinstance(resolution, int)
                or not MIN_RESOLUTION <= resolution <= MAX_RESOLUTION):
            raise pos.error(f"resolution: expected \"auto\" or a whole number of skin vertices "
                            f"in {MIN_RESOLUTION}..{MAX_RESOLUTION}, got {resolution!r}",
                            ("resolution",), True)
    method = data.get("method")
    if method is not None:
        from facer.emotion import METHODS

        if method not in METHODS:
            raise pos.error(f"method: expected one of {', '.join(METHODS)}, got {method!r}",
                            ("method",), True)
    masks = data.get("masks", True)
    if not isinstance(masks, bool):
        raise pos.error(f"masks: expected true or false, got {masks!r}", ("masks",), True)
    png = data.get("png_compression", 1)
    if isinstance(png, bool) or not isinstance(png, int) or not 0 <= png <= 9:
        raise pos.error(f"png_compression: expected a zlib level 0..9, got {png!r}",
                        ("png_compression",), True)

    refs: list[Path] = []
    axes_data = data.get("axes", {})
    if not isinstance(axes_data, dict):
        raise pos.error(f"axes: expected a table [axes], got {axes_data!r}", ("axes",), True)
    _known_keys(axes_data, _AXES, ("axes",), pos, "[axes]")
    axes: dict[str, tuple[str, ...]] = {}
    defaults = {"expression": "neutral", "identity": "builtin", "camera": "front"}
    for axis in _AXES:
        values = axes_data.get(axis, [defaults[axis]])
        where = ("axes", axis)
        if isinstance(values, str):
            values = [values]
        if not isinstance(values, list) or not values:
            raise pos.error(f"axes.{axis}: expected a non-empty list of spec strings, got "
                            f"{values!r}", where, True)
        for k, spec in enumerate(values):
            _check_spec(axis, spec, (*where, k), pos, base, kind, refs)
        if len(set(values)) != len(values):
            dup = next(v for v in values if values.count(v) > 1)
            raise pos.error(f"axes.{axis}: {dup!r} is listed twice", where, True)
        axes[axis] = tuple(values)

    sample = None
    if "sample" in data:
        sample = _parse_sample(data["sample"], pos, base, kind, refs)
    h = hashlib.sha256(raw)
    for ref in sorted(set(refs)):
        h.update(str(ref).encode())
        if ref.is_file():
            h.update(ref.read_bytes())
        elif ref.is_dir():
            for f in sorted(q for q in ref.rglob("*") if q.is_file()):
                h.update(f.name.encode())
                h.update(f.read_bytes())
    return Sweep(name=name, kind=kind, size=(size[0], size[1]), fps=fps, duration=duration,
                 aa=aa, resolution=resolution, method=method, masks=masks, png_compression=png,
                 axes=axes,
                 sample=sample, base=base, path=pos.path, sha256=h.hexdigest(), data=data)


# -- pieces ---------------------------------------------------------------------------------

def _known_keys(table: dict, known: tuple[str, ...], where: tuple, pos: TomlPositions,
                what: str) -> None:
    from facer.errors import UnknownNameError

    unknown = [k for k in table if k not in known]
    if unknown:
        err = UnknownNameError(f"{what} key", unknown, known)
        raise pos.error(str(err), (*where, unknown[0]))


def _number(data: dict, key: str, default: float, pos: TomlPositions, lo: float) -> float:
    value = data.get(key, default)
    if isinstance(value, bool) or not isinstance(value, (int, float)) or \
            not math.isfinite(value) or value < lo:
        raise pos.error(f"{key}: expected a positive number, got {value!r}", (key,), True)
    return float(value)


def _range(value: Any, where: tuple, pos: TomlPositions, what: str, lo: float,
           hi: float) -> tuple[float, float]:
    if (not isinstance(value, list) or len(value) != 2
            or not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in value)):
        raise pos.error(f"{what}: expected [low, high] (two numbers), got {value!r}", where, True)
    a, b = float(value[0]), float(value[1])
    if not (lo <= a <= b <= hi):
        raise pos.error(f"{what}: expected {lo:g} <= low <= high <= {hi:g}, got {value!r}",
                        where, True)
    return a, b


def _check_spec(axis: str, spec: Any, where: tuple, pos: TomlPositions, base: Path, kind: str,
                refs: list[Path], sampled: bool = False) -> None:
    if not isinstance(spec, str) or not spec.strip():
        raise pos.error(f"{axis}: expected a spec string, got {spec!r}", where, True)
    try:
        if axis == "expression":
            ref = check_expression(spec, base, kind, pos, where)
        elif axis == "identity":
            ref = check_identity(spec, base, sampled)
        else:
            from facer.render.scene import parse_camera

            parse_camera(spec)
            ref = None
    except FormatError as err:
        if err.path is not None and err.path == pos.path:  # located in the sweep already
            raise
        raise pos.error(f"{axis} {spec!r}: {err}", where, True) from None
    except FacerError as err:
        raise pos.error(f"{axis} {spec!r}: {err}", where, True) from None
    if ref is not None:
        refs.append(ref)


def check_expression(spec: str, base: Path, kind: str, pos: TomlPositions | None = None,
                     where: tuple = ()) -> Path | None:
    """Validate an expression spec; returns the file it names (clips), if any."""
    form, _, rest = spec.partition(":")
    if spec == "neutral":
        return None
    if form == "preset" and rest:
        from facer.emotion import load_presets
        from facer.errors import UnknownNameError

        name, _, variant = rest.partition(":")
        presets = load_presets()
        if name not in presets:
            raise UnknownNameError("preset", [name], sorted(presets))
        if variant and variant not in presets[name].variants:
            raise UnknownNameError(f"variant of preset {name!r}", [variant],
                                   sorted(presets[name].variants))
        return None
    if form == "aus" and rest:
        from facer.facs import parse_code

        line = col = None
        if pos is not None:
            at = pos.string_column(where, 4)
            line, col = at if at else (None, None)
        parse_code(rest, path=None if pos is None else pos.path, line=line, col=col)
        return None
    if form == "at" and rest:
        parse_point(rest)
        return None
    if form == "clip" and rest:
        if kind != "clip":
            raise FacerError("clip expressions need kind = \"clip\" (a still is one pose)")
        p = Path(rest) if Path(rest).is_absolute() else base / rest
        if not p.is_file():
            raise FacerError(f"clip file not found: {p}")
        return p
    raise FacerError(f"expected one of {', '.join(EXPRESSION_FORMS)}, got {spec!r}")


def parse_point(text: str) -> tuple[float, float]:
    """``"0.7,0.3"`` -> (0.7, 0.3), each in -1..1."""
    parts = text.split(",")
    try:
        v, a = (float(x) for x in parts)
    except ValueError:
        raise FacerError(f"expected VALENCE,AROUSAL like 0.7,0.3, got {text!r}") from None
    if not (-1.0 <= v <= 1.0 and -1.0 <= a <= 1.0):
        raise FacerError(f"expected valence and arousal in -1..1, got {text!r}")
    return v, a


def identity_of(spec: str, base: Path, sampled: bool = False):
    """What an identity spec names: ``("builtin", None, None)``, ``("identity", Identity,
    file or None)`` (a NAME, FILE.toml, random:SEED or key=value,... of the identity space,
    and the file it was read from) or ``("face", None, face file)``. With ``sampled``,
    ``random`` (a seed drawn per item, :mod:`facer.batch.items`) gives ``("random", None,
    None)``. Paths are relative to ``base``; problems are :class:`FacerError`."""
    from facer.errors import UnknownNameError
    from facer.identity.params import load_identity_file, parse_spec, shipped_identities

    text = spec.strip()
    if text == "builtin":
        return "builtin", None, None
    if text == "random":
        if sampled:
            return "random", None, None
        raise FacerError("'random' draws a new identity per item, so it belongs in [sample] "
                         "(identity = \"random\"); on [axes] give its seed: random:SEED")
    if ">" in text:
        raise FacerError("an identity morph (A>B) is a clip's DOF, not one identity; list "
                         "the identities instead")
    if text.startswith("random:") or "=" in text:
        return "identity", parse_spec(text), None
    p = Path(text) if Path(text).is_absolute() else base / text
    if text.lower().endswith(".toml"):
        if not p.is_file():
            raise FacerError(f"identity file not found: {p}")
        return "identity", load_identity_file(p)[0], p
    if p.exists():
        from facer.io.faces import face_kind

        face_kind(p)
        return "face", None, p
    if any(c in text for c in "/\\."):
        raise FacerError(f"face file not found: {p}")
    shipped = shipped_identities()
    if text not in shipped:
        forms = ["builtin", "random:SEED", "key=value,...", "FILE.toml", "a face file"]
        if sampled:
            forms.insert(1, "random")
        raise UnknownNameError("identity", [text], sorted(shipped) + forms)
    return "identity", load_identity_file(shipped[text])[0], shipped[text]


def check_identity(spec: str, base: Path, sampled: bool = False) -> Path | None:
    """Validate an identity spec (see :func:`identity_of`); returns the file it names, if any
    (a face file, an identity file or a named identity's file: they enter the sweep's hash)."""
    return identity_of(spec, base, sampled)[2]


def _parse_sample(table: Any, pos: TomlPositions, base: Path, kind: str,
                  refs: list[Path]) -> Sample:
    from facer.facs import AU_CATALOGUE, split_key

    if not isinstance(table, dict):
        raise pos.error(f"sample: expected a table [sample], got {table!r}", ("sample",), True)
    _known_keys(table, _SAMPLE, ("sample",), pos, "[sample]")
    for key in ("count", "seed"):
        v = table.get(key)
        if key not in table:
            raise pos.error(f"[sample]: expected '{key} = ...' (a whole number)", ("sample",))
        if isinstance(v, bool) or not isinstance(v, int) or v < (1 if key == "count" else 0):
            raise pos.error(f"sample.{key}: expected a whole number >= "
                            f"{1 if key == 'count' else 0}, got {v!r}", ("sample", key), True)
    aus = plane = identity = camera = None
    if "aus" in table and "plane" in table:
        raise pos.error("[sample]: give 'aus' or 'plane', not both (each makes the expression)",
                        ("sample", "plane"))
    if "aus" in table:
        t = table["aus"]
        if not isinstance(t, dict) or not t:
            raise pos.error(f"sample.aus: expected a table like {{ AU12 = [0, 1] }}, got {t!r}",
                            ("sample", "aus"), True)
        aus = {}
        for key, rng in t.items():
            where = ("sample", "aus", key)
            try:
                number, _ = split_key(key)
            except FacerError as err:
                raise pos.error(f"sample.aus: {err}", where) from None
            if number not in AU_CATALOGUE:
                raise pos.error(f"sample.aus: AU{number} is not in the FACS catalogue", where)
            aus[key] = _range(rng, where, pos, f"sample.aus.{key}", 0.0, 1.0)
    if "plane" in table:
        t = table["plane"]
        where = ("sample", "plane")
        if isinstance(t, str):
            if t not in PLANE_SHAPES:
                raise pos.error(f"sample.plane: expected one of {', '.join(PLANE_SHAPES)} or "
                                f"{{ valence = [lo, hi], arousal = [lo, hi] }}, got {t!r}",
                                where, True)
            plane = (t, (-1.0, 1.0), (-1.0, 1.0))
        elif isinstance(t, dict):
            _known_keys(t, ("valence", "arousal"), where, pos, "sample.plane")
            plane = ("box",
                     _range(t.get("valence", [-1, 1]), (*where, "valence"), pos,
                            "sample.plane.valence", -1.0, 1.0),
                     _range(t.get("arousal", [-1, 1]), (*where, "arousal"), pos,
                            "sample.plane.arousal", -1.0, 1.0))
        else:
            raise pos.error(f"sample.plane: expected \"disc\", \"square\" or a table, got {t!r}",
                            where, True)
    pool = None
    if "identity" in table and isinstance(table["identity"], dict):
        t = table["identity"]
        where = ("sample", "identity")
        _known_keys(t, ("random",), where, pos, "sample.identity")
        n = t.get("random")
        if isinstance(n, bool) or not isinstance(n, int) or not 1 <= n <= MAX_POOL:
            raise pos.error(f"sample.identity: expected {{ random = N }}, N people in the pool "
                            f"(a whole number in 1..{MAX_POOL}), got {n!r}",
                            (*where, "random") if "random" in t else where, True)
        pool = n
    elif "identity" in table:
        t = table["identity"]
        t = [t] if isinstance(t, str) else t
        if not isinstance(t, list) or not t:
            raise pos.error(f"sample.identity: expected identity specs (a string or a list) or "
                            f"{{ random = N }}, got {t!r}", ("sample", "identity"), True)
        for k, spec in enumerate(t):
            where = ("sample", "identity", k) if isinstance(table["identity"], list) else \
                ("sample", "identity")
            _check_spec("identity", spec, where, pos, base, kind, refs, sampled=True)
        identity = tuple(t)
    if "camera" in table:
        t = table["camera"]
        where = ("sample", "camera")
        if not isinstance(t, dict):
            raise pos.error(f"sample.camera: expected {{ azimuth = [lo, hi], elevation = "
                            f"[lo, hi] }}, got {t!r}", where, True)
        _known_keys(t, ("azimuth", "elevation"), where, pos, "sample.camera")
        camera = (_range(t.get("azimuth", [0, 0]), (*where, "azimuth"), pos,
                         "sample.camera.azimuth", -180.0, 180.0),
                  _range(t.get("elevation", [0, 0]), (*where, "elevation"), pos,
                         "sample.camera.elevation", -80.0, 80.0))
    return Sample(count=table["count"], seed=table["seed"], aus=aus, plane=plane,
                  identity=identity, identity_pool=pool, camera=camera)
