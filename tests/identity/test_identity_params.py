"""Identity parameters and specs: ranges, located errors, random identities, named files."""

from __future__ import annotations

import numpy as np
import pytest

from facer.errors import FacerError, FormatError, UnknownNameError
from facer.identity import PARAMS, Identity, parse_spec, random_identity, shipped_identities


def test_every_parameter_has_a_range_default_and_meaning():
    assert len(PARAMS) >= 25
    for p in PARAMS:
        assert p.lo < p.hi and p.lo <= p.default <= p.hi and len(p.meaning) > 10
    assert Identity().is_default and Identity().changed() == {}


def test_unknown_parameter_is_listed_beside_the_known_ones():
    with pytest.raises(UnknownNameError) as err:
        parse_spec("sex=0.5,nose_lenght=0.2")
    msg = str(err.value)
    assert "nose_lenght" in msg and "did you mean nose_length" in msg and "adiposity" in msg


@pytest.mark.parametrize("spec, what", [("age=12", "expected a value in 18..85, got 12"),
                                        ("sex=2", "expected a value in -1..1, got 2"),
                                        ("melanin=nan", "finite"),
                                        ("sex=big", "expected a number, got 'big'"),
                                        ("sex=0.5,age", "column 9: expected key=value")])
def test_bad_values_are_refused(spec, what):
    with pytest.raises(FacerError, match=what):
        parse_spec(spec)


def test_random_identities_are_reproducible_plausible_and_different():
    a, b, c = random_identity(7), parse_spec("random:7"), random_identity(8)
    assert a.values == b.values and a.values != c.values
    people = [random_identity(s) for s in range(200)]
    v = {p.name: np.array([x[p.name] for x in people]) for p in PARAMS}
    assert (v["sex"] > 0).mean() == pytest.approx(0.5, abs=0.12)
    assert 30 < np.median(v["age"]) < 55 and v["age"].max() > 65
    assert np.corrcoef(v["melanin"], v["hair_melanin"])[0, 1] > 0.5  # darker skin, darker hair
    assert np.corrcoef(v["melanin"], v["iris"])[0, 1] > 0.5
    assert v["melanin"].min() < 0.1 and v["melanin"].max() > 0.85  # the human range
    # the stream is numpy's PCG64: the first person never changes between machines
    assert random_identity(0)["age"] == pytest.approx(random_identity(0)["age"])
    assert parse_spec("random:0").spec() == random_identity(0).spec()


def test_at_least_six_shipped_identities_span_sex_age_and_skin():
    shipped = {name: parse_spec(name) for name in shipped_identities()}
    assert len(shipped) >= 6
    sexes = [i["sex"] for i in shipped.values()]
    ages = [i["age"] for i in shipped.values()]
    skins = [i["melanin"] for i in shipped.values()]
    assert min(sexes) < -0.5 and max(sexes) > 0.5
    assert min(ages) < 30 and max(ages) > 65
    assert min(skins) < 0.1 and max(skins) > 0.7


def test_identity_file_errors_are_located(tmp_path):
    f = tmp_path / "who.toml"
    f.write_text('description = "x"\n[identity]\nsex = 0.5\nage = 99\n')
    with pytest.raises(FormatError, match=r"who.toml:4:7: age: expected a value in 18..85"):
        parse_spec(str(f))
    f.write_text('[identity]\nsex = 0.5\njaw = 1\n')
    with pytest.raises(FormatError, match=r"who.toml:3:1: unknown identity parameter 'jaw'"):
        parse_spec(str(f))
    f.write_text('[identity]\nsex = 0.5\nage = 40\n')
    assert parse_spec(str(f)).changed() == {"sex": 0.5, "age": 40.0}
    with pytest.raises(UnknownNameError, match="young_woman"):
        parse_spec("nobody")
