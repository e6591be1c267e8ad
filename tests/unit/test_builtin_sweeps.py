"""Built-in sweeps: loaded by name like a sweep file, listed by `linmotor list`; dcarc-case1-robust
holds the bands it describes."""

from __future__ import annotations

import pytest

from linmotor import cli, sweeps


@pytest.mark.slow
def test_dcarc_case1_robust_is_the_stage_known_to_a_band():
    """(Every one of its 256 cases is validated as it is loaded.)"""
    sw = sweeps.load("dcarc-case1-robust")
    assert sw.name == "dcarc-case1-robust" and len(sw.cases) == 256
    assert sw.controllers == ("PID", "DCARC1", "DCARC1-fast")
    bands = {"plant.motor.payload": (0.0, 10.0), "plant.motor.viscous": (0.14, 0.26),
             "plant.flexible.frequency": (400.0, 800.0), "plant.flexible.damping": (0.02, 0.05),
             "plant.flexible.load_fraction": (0.2, 0.4), "plant.amplifier.bandwidth": (1000.0, 3000.0)}
    for path, (lo, hi) in bands.items():
        xs = [c.params[path] for c in sw.cases]
        assert lo <= min(xs) and max(xs) <= hi + 1e-12, path
        assert min(xs) < lo + 0.02 * (hi - lo) and max(xs) > hi - 0.02 * (hi - lo), path  # the band is covered
    from linmotor import scenarios

    s = scenarios.load(sw.base, sw.cases[0].overrides)
    assert s.config.plant.flexible.sensor == "motor" and s.stage.plant.amplifier is not None


def test_built_in_sweeps_are_listed(capsys):
    assert cli.main(["list"]) == 0
    out = capsys.readouterr().out
    assert any(line.split()[:1] == ["dcarc-case1-robust"] for line in out.splitlines())


def test_an_unknown_sweep_name_names_the_built_in_ones():
    with pytest.raises(sweeps.SweepError, match="no such file: accepted is a sweep file or a built-in sweep "
                                                "\\(dcarc-case1-robust\\)"):
        sweeps.load("dcarc-case1-robus")
