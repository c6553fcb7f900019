"""The built-in face's AU map: FACS action units as groups of its muscle and joint DOFs.

Each AU key names the DOFs it moves and the gain per unit of intensity (morph DOFs are muscle
contractions 0..1; joint gains are radians at full intensity). Bilateral AUs are defined by
their halves (``AU12L``, ``AU12R``); ``AU12`` is both (the AU map's side rule). The grouping
follows the muscular basis of FACS (docs: facs.md); head and eye directions are signed joint
DOFs, one per exclusive pair (51/52 -> ``head.ry``, ...).

``presets/au/builtin.toml`` is this table written as data (:func:`to_toml`); a test keeps the
two equal.
"""

from __future__ import annotations

__all__ = ["AU_TABLE", "SIDED", "to_toml", "all_keys"]

# AU number -> {DOF: gain} for the left half ("{s}" is the side), or the whole AU if midline.
_SIDED: dict[int, dict[str, float]] = {
    1: {"frontalis_medialis_{s}": 1.0},
    2: {"frontalis_lateralis_{s}": 1.0, "frontalis_medialis_{s}": 0.12},
    4: {"corrugator_{s}": 1.0, "depressor_supercilii_{s}": 0.8},
    5: {"levator_palpebrae_{s}": 1.0},
    6: {"orbicularis_oculi_orbital_{s}": 1.0},
    7: {"orbicularis_oculi_palpebral_{s}": 1.0},
    9: {"levator_labii_alaeque_nasi_{s}": 1.0, "depressor_supercilii_{s}": 0.25},
    10: {"levator_labii_{s}": 1.0},
    11: {"zygomaticus_minor_{s}": 1.0},
    12: {"zygomaticus_major_{s}": 1.0},
    13: {"levator_anguli_oris_{s}": 1.0},
    14: {"buccinator_{s}": 1.0},
    15: {"depressor_anguli_oris_{s}": 1.0},
    16: {"depressor_labii_{s}": 1.0},
    20: {"risorius_{s}": 1.0},
    34: {"buccal_puff_{s}": 1.0},
    41: {"lid_close_{s}": 0.35},
    42: {"lid_close_{s}": 0.62, "orbicularis_oculi_palpebral_{s}": 0.3},
    43: {"lid_close_{s}": 1.0},
    44: {"orbicularis_oculi_palpebral_{s}": 1.0, "lid_close_{s}": 0.2},
    46: {"lid_close_{s}": 1.0, "orbicularis_oculi_orbital_{s}": 0.55},
}
#: Both halves at once, when FACS scores the AU without a side but the rig has halves.
_BOTH: dict[int, dict[str, float]] = {
    45: {"lid_close_{s}": 1.0},
}
_SIDES_OF_JOINT: dict[int, dict[str, float]] = {
    30: {"jaw.ry": 0.12},  # AU30L: the jaw to the subject's left (+ry); AU30R the opposite
}
_MIDLINE: dict[int, dict[str, float]] = {
    17: {"mentalis": 1.0},
    18: {"incisivii": 1.0},
    22: {"orbicularis_oris_funnel": 1.0},
    23: {"orbicularis_oris_tight": 1.0},
    24: {"orbicularis_oris_press": 1.0},
    25: {"lips_part": 1.0},
    26: {"jaw.rx": 0.22, "lips_part": 0.2, "lower_lip_rest": 1.0},
    27: {"jaw.rx": 0.46, "lips_part": 0.35, "risorius_L": 0.2, "risorius_R": 0.2},
    28: {"orbicularis_oris_suck": 1.0},
    33: {"buccal_puff_L": 1.0, "buccal_puff_R": 1.0, "orbicularis_oris_press": 0.4},
    35: {"buccal_suck_L": 1.0, "buccal_suck_R": 1.0, "orbicularis_oris_tight": 0.3},
    38: {"nasalis_alar_L": 1.0, "nasalis_alar_R": 1.0},
    39: {"nasalis_transverse_L": 1.0, "nasalis_transverse_R": 1.0},
    # head: yaw +ry turns the face to the subject's left, +rx nods down, +rz tilts to the right
    51: {"head.ry": 0.35, "neck.ry": 0.2},
    52: {"head.ry": -0.35, "neck.ry": -0.2},
    53: {"head.rx": -0.14, "neck.rx": -0.18},
    54: {"head.rx": 0.22, "neck.rx": 0.1},
    55: {"head.rz": -0.2, "neck.rz": -0.08},
    56: {"head.rz": 0.2, "neck.rz": 0.08},
    57: {"neck.rx": 0.15, "head.rx": -0.15},
    58: {"neck.rx": -0.15, "head.rx": 0.15},
    # eyes: +ry turns the gaze to the subject's left, +rx down
    61: {"eye_L.ry": 0.45, "eye_R.ry": 0.45},
    62: {"eye_L.ry": -0.45, "eye_R.ry": -0.45},
    63: {"eye_L.rx": -0.38, "eye_R.rx": -0.38},
    64: {"eye_L.rx": 0.38, "eye_R.rx": 0.38},
}


def _order(key: str) -> tuple[int, int]:
    side = key[-1] if key[-1] in "LR" else ""
    return int(key[2:len(key) - len(side)]), ("", "L", "R").index(side)


def _build() -> dict[str, dict[str, float]]:
    table: dict[str, dict[str, float]] = {}
    for number, gains in _SIDED.items():
        for side in "LR":
            table[f"AU{number}{side}"] = {k.format(s=side): v for k, v in gains.items()}
    for number, gains in _BOTH.items():
        table[f"AU{number}"] = {k.format(s=s): v for k, v in gains.items() for s in "LR"}
        for side in "LR":
            table[f"AU{number}{side}"] = {k.format(s=side): v for k, v in gains.items()}
    for number, gains in _SIDES_OF_JOINT.items():
        table[f"AU{number}L"] = dict(gains)
        table[f"AU{number}R"] = {k: -v for k, v in gains.items()}
    for number, gains in _MIDLINE.items():
        table[f"AU{number}"] = dict(gains)
    return table


#: AU key -> {DOF: gain}, the built-in face's AU map.
AU_TABLE: dict[str, dict[str, float]] = _build()
#: AU numbers with left and right halves.
SIDED = tuple(sorted(_SIDED) + sorted(_SIDES_OF_JOINT))

NAME = "builtin"
DESCRIPTION = ("AU map of facer's built-in procedural face: each AU drives the artificial "
               "muscles of its FACS muscular basis (morph DOFs, 0..1) and head, jaw and eye "
               "joints (radians).")


def all_keys() -> tuple[str, ...]:
    """Every AU key the face answers: the table's keys plus the bilateral form of each pair."""
    keys = set(AU_TABLE)
    keys.update(f"AU{n}" for n in SIDED)
    return tuple(sorted(keys, key=_order))


def gains_of(key: str) -> dict[str, float]:
    """{DOF: gain} of ``key``, the bilateral form summing the halves."""
    if key in AU_TABLE:
        return dict(AU_TABLE[key])
    out: dict[str, float] = {}
    for side in "LR":
        for dof, g in AU_TABLE[f"{key}{side}"].items():
            out[dof] = out.get(dof, 0.0) + g
    return out


def to_toml() -> str:
    """The AU map as TOML text (presets/au/builtin.toml)."""
    import tomli_w

    header = ("# The AU map of facer's built-in face (generated from facer/face/au.py; a test keeps\n"
              "# them equal). AU key -> DOF = gain: morph DOFs are muscle contractions (0..1),\n"
              "# joint DOFs radians at full intensity. AU12 means AU12L + AU12R.\n")
    data: dict[str, object] = {"name": NAME, "description": DESCRIPTION}
    for key in sorted(AU_TABLE, key=_order):
        data[key] = AU_TABLE[key]
    return header + tomli_w.dumps(data)
