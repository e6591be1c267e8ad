"""Built-in sweeps: loaded by name like a sweep file, listed by `linmotor list`; dcarc-case1-robust
holds the bands it describes."""

from __future__ import annotations

import numpy as np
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
                                                "\\(dcarc-case1-robust, dcarc-case1-robust-tune\\)"):
        sweeps.load("dcarc-case1-robus")


def test_the_tuning_sweep_is_the_first_cases_of_the_robust_sweep():
    import tomllib
    from importlib import resources

    from linmotor.sweeps.design import unit_points

    def text(name):
        return tomllib.loads(resources.files("linmotor.sweeps").joinpath("builtin", f"{name}.toml").read_text())

    tune, robust = text("dcarc-case1-robust-tune"), text("dcarc-case1-robust")
    assert tune["vary"] == robust["vary"] and tune["base"] == robust["base"]
    assert (tune["design"], tune["seed"], tune["samples"]) == (robust["design"], robust["seed"], 32)
    assert tune["set"] == {"duration": 2.6}
    # the first 32 points of the scrambled Sobol' sequence do not depend on how many follow
    np.testing.assert_array_equal(unit_points("sobol", 32, 6, 18), unit_points("sobol", 256, 6, 18)[:32])
    assert len(sweeps.load("dcarc-case1-robust-tune").cases) == 32


@pytest.mark.slow
def test_the_pid_robust_preset_keeps_the_default_margins_on_every_tuning_case():
    """The loop model of `linmotor analyze`, called here on each case (not through the tuning's
    constraint code): phase margin >= 30 deg, gain margin >= 6 dB, peak |S| <= 6 dB, stable."""
    from linmotor import scenarios
    from linmotor.analysis import loop_model, margins

    tune = sweeps.load("dcarc-case1-robust-tune")
    worst_pm, worst_s = 180.0, -100.0
    for case in tune.cases:
        s = scenarios.load(tune.base, {**case.overrides, "controllers[PID].preset": "PID-robust"})
        m = margins(loop_model(s.stage, s.controller("PID"), s.options))
        assert m["closed_loop_stable"], case.overrides
        assert m["gain_margin_db"] is None or m["gain_margin_db"] >= 6.0, case.overrides
        worst_pm, worst_s = min(worst_pm, m["phase_margin_deg"]), max(worst_s, m["sensitivity_peak_db"])
    assert worst_pm >= 30.0 and worst_s <= 6.0, (worst_pm, worst_s)
