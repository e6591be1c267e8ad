"""linmotor.scenarios.update: the fitted values go into the base in the base's units, around the
parts of the base the fit does not measure (payload, friction b), everything else kept."""

from __future__ import annotations

from types import SimpleNamespace

import pytest

from linmotor import scenarios
from linmotor.scenarios.update import render, with_motion


def _est(units, kf=1.0, **kw):
    v = dict(mass=0.2, viscous=0.3, coulomb=0.12, bias=0.01, cogging=None)
    v.update(kw)
    return SimpleNamespace(units=units, kf=kf, **v)


def test_an_estimate_per_volt_into_a_base_in_newtons_is_multiplied_by_its_kf():
    base, _ = scenarios.load_config("padob-case1")        # units N
    d0 = base.model_dump(mode="python", exclude_none=True)
    kf = d0["plant"]["motor"]["kf"]
    data, replaced, notes = with_motion(base, _est("V", viscous=5.0 / kf))
    assert any("converted from V to the base's N" in n for n in notes)
    m = data["plant"]["motor"]
    assert m["mass"] + m.get("payload", 0.0) == pytest.approx(0.2 * kf)
    fr = [f for f in data["plant"]["forces"] if f["type"] == "friction"][0]
    b_other = fr.get("b", 0.0)
    assert b_other > 0 and m["viscous"] + b_other == pytest.approx(5.0)     # the friction's own b is kept
    assert fr["fc"] == pytest.approx(0.12 * kf)
    assert data["plant"]["external"]["bias"] == pytest.approx(0.01 * kf)
    assert data["reference"] == d0["reference"] and data["sim"] == d0["sim"] and data["encoder"] == d0["encoder"]
    text = render(data, "identify motion", "log.csv", "Scenario padob-case1", replaced, notes)
    assert text.startswith("# Scenario padob-case1 with the values identified from log.csv")
    _, _, notes = with_motion(base, _est("V", viscous=0.1 * b_other / kf))   # below the friction's b
    assert any("plant.motor.viscous is written as 0" in n for n in notes)


def test_the_base_payload_is_kept_and_a_mass_below_it_is_refused():
    base, _ = scenarios.load_config("dcarc-case2-payload")    # units V, payload in kg
    d0 = base.model_dump(mode="python", exclude_none=True)
    kf, payload = d0["plant"]["motor"]["kf"], d0["plant"]["motor"]["payload"]
    assert payload > 0
    total = 0.1 + payload / kf + 0.003
    data, _, notes = with_motion(base, _est("V", mass=total))
    assert data["plant"]["motor"]["payload"] == payload
    assert data["plant"]["motor"]["mass"] == pytest.approx(0.103)
    with pytest.raises(ValueError, match="payload"):
        with_motion(base, _est("V", mass=0.5 * payload / kf))
