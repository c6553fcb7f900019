"""Identity parameters: names, ranges, defaults, meanings; validation; the four spec forms.

An :class:`Identity` is a value for each parameter of :data:`PARAMS` (missing ones take their
defaults; the default identity is the built-in face unchanged). Every parameter is continuous
and refused outside its range. Specs (what ``--identity`` and ``builtin_face(identity=...)``
take)::

    "NAME"             presets/identities/NAME.toml ($FACER_IDENTITIES, else the checkout's
                       presets/identities, else the packaged copy)
    "FILE.toml"        an identity file (schema below)
    "random:SEED"      a plausible person drawn from :func:`random_identity` (numpy PCG64)
    "key=value,..."    parameters over the default, e.g. "sex=0.8,age=60"

Identity file (TOML, read through :mod:`facer.tomlpos`, so errors say file:line:col)::

    description = "a woman in her sixties"     # optional
    [identity]
    sex = 0.8
    age = 62

Numeric only (no pyvista, no colour-science).
"""

from __future__ import annotations

import hashlib
import json
import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from facer.errors import FacerError, FormatError, UnknownNameError

__all__ = ["Param", "PARAMS", "PARAM_NAMES", "Identity", "parse_spec", "random_identity",
           "identity_dirs", "shipped_identities", "load_identity_file", "RANDOM_MODEL"]


@dataclass(frozen=True)
class Param:
    """One identity parameter: ``name`` in ``lo..hi`` (default ``default``)."""

    name: str
    lo: float
    hi: float
    default: float
    group: str
    meaning: str


#: Every identity parameter. Shape offsets are in -1..1 (0: the built-in face), scales are
#: factors, appearance parameters are pigment fractions in 0..1.
PARAMS: tuple[Param, ...] = (
    Param("sex", -1.0, 1.0, 0.0, "global",
          "-1 masculine .. +1 feminine: brow ridge, brows, jaw, chin, nose, lips, eyes, neck, "
          "head size and forehead slope together (and the hair style random:SEED draws)"),
    Param("age", 18.0, 85.0, 30.0, "global",
          "years: from 30 on, soft-tissue sag (jowls, cheeks, brows, under the chin), thinner "
          "lips, eye bags, hooded lids, nasolabial and forehead lines at rest, greying hair, "
          "thinner and greying brows"),
    Param("adiposity", -1.0, 1.0, 0.0, "global",
          "-1 lean .. +1 heavy: cheeks, jowls, under the chin and head width"),
    Param("head_height", 0.9, 1.1, 1.0, "global", "vertical scale of the head (factor)"),
    Param("head_width", 0.9, 1.1, 1.0, "global", "horizontal scale of the head (factor)"),
    Param("brow_ridge", -1.0, 1.0, 0.0, "shape", "-1 flat .. +1 prominent supraorbital ridge"),
    Param("forehead_slope", -1.0, 1.0, 0.0, "shape", "-1 upright .. +1 sloping back"),
    Param("cheekbones", -1.0, 1.0, 0.0, "shape", "-1 flat .. +1 high, prominent cheekbones"),
    Param("jaw_width", -1.0, 1.0, 0.0, "shape", "-1 narrow .. +1 wide jaw at its angles"),
    Param("jaw_angle", -1.0, 1.0, 0.0, "shape", "-1 soft, high angle .. +1 square, low angle"),
    Param("chin", -1.0, 1.0, 0.0, "shape", "-1 receding .. +1 projecting, longer chin"),
    Param("nose_length", -1.0, 1.0, 0.0, "shape", "-1 short .. +1 long nose (tip lower)"),
    Param("nose_width", -1.0, 1.0, 0.0, "shape", "-1 narrow .. +1 wide nostril wings"),
    Param("nose_bridge", -1.0, 1.0, 0.0, "shape", "-1 low .. +1 high nasal bridge"),
    Param("nose_tip", -1.0, 1.0, 0.0, "shape", "-1 drooping, flat .. +1 upturned, projecting tip"),
    Param("lip_fullness", -1.0, 1.0, 0.0, "shape", "-1 thin .. +1 full lips"),
    Param("lip_width", -1.0, 1.0, 0.0, "shape", "-1 narrow .. +1 wide mouth"),
    Param("cupid_bow", -1.0, 1.0, 0.0, "shape",
          "-1 flat .. +1 marked cupid's bow (the peaks of the upper lip beside the philtrum)"),
    Param("eye_size", -1.0, 1.0, 0.0, "shape", "-1 small .. +1 large eyes (eyeball and lids)"),
    Param("eye_spacing", -1.0, 1.0, 0.0, "shape", "-1 close-set .. +1 wide-set eyes"),
    Param("eye_tilt", -1.0, 1.0, 0.0, "shape", "-1 outer corners down .. +1 outer corners up"),
    Param("lid_fold", -1.0, 1.0, 0.0, "shape",
          "-1 deep-set, a high crease under a hollow .. +1 hooded: the fold under the brow "
          "over the crease and an epicanthic fold over the inner corner (age and adiposity "
          "add to it)"),
    Param("ear_size", -1.0, 1.0, 0.0, "shape",
          "-1 small .. +1 large ears (acts where the face has ear landmarks)"),
    Param("ear_protrusion", -1.0, 1.0, 0.0, "shape",
          "-1 flat .. +1 protruding ears (acts where the face has ear landmarks)"),
    Param("neck_width", -1.0, 1.0, 0.0, "shape",
          "-1 slender .. +1 thick neck (masculine sex, adiposity and age add to it)"),
    Param("neck_length", -1.0, 1.0, 0.0, "shape",
          "-1 short .. +1 long neck (feminine sex adds to it, adiposity and age take from it)"),
    Param("asymmetry", -1.0, 1.0, 0.0, "shape",
          "a mild natural asymmetry (brow, eye, mouth corner, nose tip and chin off the "
          "midline); the sign picks the side"),
    Param("melanin", 0.0, 1.0, 0.22, "appearance",
          "epidermal melanin, 0 very fair .. 1 very dark skin (a spectral skin model)"),
    Param("haemoglobin", 0.0, 1.0, 0.5, "appearance",
          "dermal blood, 0 pale .. 1 ruddy (a spectral skin model)"),
    Param("iris", 0.0, 1.0, 0.75, "appearance",
          "iris pigment: 0 blue, 0.3 green, 0.5 hazel, 0.75 brown, 1 dark brown"),
    Param("hair_melanin", 0.0, 1.0, 0.75, "appearance",
          "hair and brow eumelanin: 0 platinum blond .. 1 black"),
    Param("hair_red", 0.0, 1.0, 0.0, "appearance", "hair and brow pheomelanin: 0 none .. 1 red"),
    Param("hair_length", 0.0, 1.0, 0.5, "hair",
          "scalp hair style: 0 shaved (stubble), 0.25 close crop, 0.5 short (the built-in "
          "face's), 1 a bob (a fuller crown; over the ears, standing off them, to the jaw "
          "line at the sides; down to the nape)"),
    Param("hair_recession", 0.0, 1.0, 0.0, "hair",
          "0 a full hairline, 0.4 receded temples, 0.7 a bald crown, 1 bald on top (a fringe "
          "round the sides and the back)"),
)
PARAM_NAMES = tuple(p.name for p in PARAMS)
_BY_NAME = {p.name: p for p in PARAMS}


@dataclass(frozen=True, eq=False)
class Identity:
    """Values of the identity parameters (missing names take their defaults).

    ``values`` : {parameter name: float}, all of :data:`PARAMS`, validated (unknown names
    listed beside the known ones, values outside their ranges refused); ``name`` : where it
    came from ("default", a preset name, "random:7", ...).
    """

    values: Mapping[str, float] = field(default_factory=dict)
    name: str = "default"

    def __post_init__(self) -> None:
        given = dict(self.values)
        check_values(given, where=f"identity {self.name!r}")
        full = {p.name: float(given.get(p.name, p.default)) for p in PARAMS}
        object.__setattr__(self, "values", full)

    def __getitem__(self, name: str) -> float:
        if name not in self.values:
            raise UnknownNameError("identity parameter", [name], PARAM_NAMES)
        return self.values[name]

    @property
    def is_default(self) -> bool:
        return all(self.values[p.name] == p.default for p in PARAMS)

    def changed(self) -> dict[str, float]:
        """{name: value} of the parameters that differ from their defaults."""
        return {p.name: self.values[p.name] for p in PARAMS
                if self.values[p.name] != p.default}

    def vector(self) -> np.ndarray:
        """(P,) float64 values in :data:`PARAM_NAMES` order."""
        return np.array([self.values[n] for n in PARAM_NAMES])

    def replace(self, **values: float) -> Identity:
        return Identity({**self.values, **values}, self.name)

    def digest(self) -> str:
        """A stable hex digest of the values (rounded to 1e-9): the identity's cache key."""
        text = json.dumps({k: round(v, 9) for k, v in self.values.items()}, sort_keys=True)
        return hashlib.sha1(text.encode()).hexdigest()

    def spec(self) -> str:
        """A ``key=value,...`` spec that gives these values back."""
        return ",".join(f"{k}={v:.6g}" for k, v in self.changed().items())

    def __repr__(self) -> str:
        return f"Identity({self.name!r}: {self.spec() or 'default'})"


def check_values(values: Mapping[str, object], where: str | None = None,
                 pos=None, path: tuple = ()) -> None:
    """Refuse unknown names (listed with the known) and values that are not finite numbers
    in range; ``pos`` (a TomlPositions) locates the problem at ``path + (name,)``."""
    unknown = [k for k in values if k not in _BY_NAME]
    if unknown:
        err = UnknownNameError("identity parameter", unknown, PARAM_NAMES)
        if pos is not None:
            raise pos.error(str(err), path + (unknown[0],))
        raise UnknownNameError("identity parameter", unknown, PARAM_NAMES, where)
    for k, v in values.items():
        p = _BY_NAME[k]
        msg = None
        if isinstance(v, bool) or not isinstance(v, (int, float, np.integer, np.floating)):
            msg = f"{k}: expected a number in {p.lo:g}..{p.hi:g}, got {v!r}"
        elif not np.isfinite(float(v)):
            msg = f"{k}: expected a finite number in {p.lo:g}..{p.hi:g}, got {v!r}"
        elif not p.lo <= float(v) <= p.hi:
            msg = f"{k}: expected a value in {p.lo:g}..{p.hi:g}, got {float(v):g}"
        if msg:
            if pos is not None:
                raise pos.error(msg, path + (k,), value=True)
            raise FacerError(f"{where}: {msg}" if where else msg)


# --------------------------------------------------------------------------------------------
# Random identities


#: The distribution ``random:SEED`` draws from (z: independent standard normals, u: uniform
#: 0..1, all from one numpy PCG64 stream seeded with SEED; every value clipped to its range).
RANDOM_MODEL = """\
sex            = ±(0.55 + 0.3 u), the sign a fair coin
age            = 18 + 67 · Beta(1.6, 2.4)   (median about 43, a tail to 85)
adiposity      = 0.35 z + 0.004 (age - 40)  (heavier with age)
head_height/_width = 1 + 0.025 z + 0.015 · max(-sex, 0)  (masculine heads larger)
shape offsets  = 0.35 z, clipped to ±0.9 (cupid_bow, lid_fold, neck_width and neck_length
                 too); asymmetry = 0.4 z
melanin        = uniform in one of three equally likely bands: 0.05..0.2, 0.2..0.5, 0.5..0.95
haemoglobin    = 0.5 + 0.15 z - 0.2 (melanin - 0.3)
iris           = 0.45 + 0.9 melanin + 0.2 z;  hair_melanin = 0.55 + 0.7 melanin + 0.2 z
hair_red       = 0.6 + 0.2 z with probability 0.08 when melanin < 0.2, else 0
hair_recession = masculine: with probability min(0.1 + 0.011 (age - 20), 0.8),
                 0.2 + 0.75 (age - 20) / 60 + 0.15 z (else 0);  feminine: 0.2 (age - 50) / 35
                 with probability 0.3 past 50 (thinning; else 0)
hair_length    = feminine: 0.82 + 0.12 z (clipped to 0.55..1); masculine: one of shaved 0,
                 close crop 0.25, short 0.5, longer 0.85 with probabilities 0.08, 0.32, 0.5,
                 0.1, plus 0.05 z; longer than 0.5 only with recession under 0.5
"""


def random_identity(seed: int) -> Identity:
    """A plausible person drawn from :data:`RANDOM_MODEL` (numpy PCG64 with ``seed``: the
    same seed gives the same person on every machine)."""
    rng = np.random.Generator(np.random.PCG64(int(seed)))
    z = rng.standard_normal(32)
    u = rng.random(8)
    sex = (0.55 + 0.3 * u[0]) * (1.0 if u[1] < 0.5 else -1.0)
    age = 18.0 + 67.0 * rng.beta(1.6, 2.4)
    v: dict[str, float] = {"sex": sex, "age": age}
    v["adiposity"] = 0.35 * z[0] + 0.004 * (age - 40.0)
    masc = max(-sex, 0.0)
    v["head_height"] = 1.0 + 0.025 * z[1] + 0.015 * masc
    v["head_width"] = 1.0 + 0.025 * z[2] + 0.015 * masc
    shape = ("brow_ridge", "forehead_slope", "cheekbones", "jaw_width", "jaw_angle", "chin",
             "nose_length", "nose_width", "nose_bridge", "nose_tip", "lip_fullness",
             "lip_width", "eye_size", "eye_spacing", "eye_tilt", "ear_size", "ear_protrusion")
    for i, name in enumerate(shape):
        v[name] = float(np.clip(0.35 * z[3 + i], -0.9, 0.9))
    v["asymmetry"] = 0.4 * z[20]
    v["cupid_bow"] = float(np.clip(0.35 * z[25], -0.9, 0.9))
    v["lid_fold"] = float(np.clip(0.35 * z[28], -0.9, 0.9))
    v["neck_width"] = float(np.clip(0.35 * z[29], -0.9, 0.9))
    v["neck_length"] = float(np.clip(0.35 * z[30], -0.9, 0.9))
    band = int(u[2] * 3)
    lo, hi = ((0.05, 0.2), (0.2, 0.5), (0.5, 0.95))[min(band, 2)]
    mel = lo + (hi - lo) * u[3]
    v["melanin"] = mel
    v["haemoglobin"] = 0.5 + 0.15 * z[21] - 0.2 * (mel - 0.3)
    v["iris"] = 0.45 + 0.9 * mel + 0.2 * z[22]
    v["hair_melanin"] = 0.55 + 0.7 * mel + 0.2 * z[23]
    v["hair_red"] = 0.6 + 0.2 * z[24] if (mel < 0.2 and u[4] < 0.08) else 0.0
    # the hair style (drawn from the stream's spare values: the other parameters of a seed
    # stay what they were before styles existed)
    if sex < 0.0:
        rec = 0.0
        if u[5] < min(0.1 + 0.011 * (age - 20.0), 0.8):
            rec = 0.2 + 0.75 * (age - 20.0) / 60.0 + 0.15 * z[26]
        k = int(np.searchsorted(np.cumsum([0.08, 0.32, 0.5]), u[6]))
        length = (0.0, 0.25, 0.5, 0.85)[k] + 0.05 * z[27]
        if rec >= 0.5:
            length = min(length, 0.5)
    else:
        rec = 0.2 * (age - 50.0) / 35.0 if (age > 50.0 and u[5] < 0.3) else 0.0
        length = float(np.clip(0.82 + 0.12 * z[27], 0.55, 1.0))
    v["hair_recession"], v["hair_length"] = rec, length
    clipped = {k: float(np.clip(x, _BY_NAME[k].lo, _BY_NAME[k].hi)) for k, x in v.items()}
    return Identity(clipped, f"random:{int(seed)}")


# --------------------------------------------------------------------------------------------
# Specs and files


def identity_dirs() -> list[Path]:
    """Where named identities are looked up, first match wins."""
    dirs = []
    env = os.environ.get("FACER_IDENTITIES")
    if env:
        dirs.append(Path(env))
    here = Path(__file__).resolve()
    dirs.append(here.parents[2] / "presets" / "identities")
    dirs.append(here.parents[1] / "data" / "presets" / "identities")
    return dirs


def shipped_identities() -> dict[str, Path]:
    """{name: file} of the named identities (first folder of :func:`identity_dirs` wins)."""
    out: dict[str, Path] = {}
    for d in identity_dirs():
        if d.is_dir():
            for f in sorted(d.glob("*.toml")):
                out.setdefault(f.stem, f)
    return out


def load_identity_file(path: str | os.PathLike) -> tuple[Identity, str]:
    """``(identity, description)`` from an identity TOML file (errors at file:line:col)."""
    from facer.tomlpos import read_toml

    data, pos = read_toml(path, "identity file")
    unknown = [k for k in data if k not in ("identity", "description")]
    if unknown:
        raise pos.error(str(UnknownNameError("key", unknown, ("description", "identity"))),
                        (unknown[0],))
    desc = data.get("description", "")
    if not isinstance(desc, str):
        raise pos.error(f"description: expected a string, got {desc!r}", ("description",),
                        value=True)
    table = data.get("identity", {})
    if not isinstance(table, dict):
        raise pos.error(f"identity: expected a table of parameters, got {table!r}",
                        ("identity",), value=True)
    check_values(table, pos=pos, path=("identity",))
    return Identity(table, Path(path).stem), desc


def _parse_pairs(text: str) -> dict[str, float]:
    values: dict[str, float] = {}
    col = 1
    for item in text.split(","):
        where = f"--identity {text!r} at column {col}"
        col += len(item) + 1
        if not item.strip():
            continue
        if "=" not in item:
            raise FacerError(f"{where}: expected key=value, got {item.strip()!r}")
        key, _, raw = item.partition("=")
        key = key.strip()
        try:
            values[key] = float(raw)
        except ValueError:
            raise FacerError(f"{where}: {key}: expected a number, got {raw.strip()!r}") from None
    check_values(values, where=f"--identity {text!r}")
    return values


def parse_spec(spec: object) -> Identity:
    """An :class:`Identity` from a spec (see the module docstring), an Identity or a mapping;
    None is the default identity."""
    if spec is None:
        return Identity()
    if isinstance(spec, Identity):
        return spec
    if isinstance(spec, Mapping):
        return Identity(dict(spec), "custom")
    if isinstance(spec, os.PathLike):
        return load_identity_file(spec)[0]
    if not isinstance(spec, str):
        raise FacerError(f"identity: expected a name, FILE.toml, random:SEED or key=value,..., "
                         f"got {spec!r}")
    text = spec.strip()
    if text in ("", "default"):
        return Identity()
    if text.startswith("random:"):
        seed = text[len("random:"):]
        if not seed.strip().isdigit():
            raise FacerError(f"--identity {spec!r}: expected random:SEED with SEED a "
                             f"non-negative integer, got {seed!r}")
        return random_identity(int(seed))
    if "=" in text:
        return Identity(_parse_pairs(text), "custom")
    if text.endswith(".toml") or os.sep in text:
        if not Path(text).exists():
            raise FormatError("identity file not found", text)
        return load_identity_file(text)[0]
    shipped = shipped_identities()
    if text not in shipped:
        raise UnknownNameError("identity", [text], sorted(shipped) + ["default", "random:SEED"])
    return load_identity_file(shipped[text])[0]
