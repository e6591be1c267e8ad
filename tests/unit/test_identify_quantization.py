"""The residual ratio is judged against what noise *and* quantization explain: a noise-free,
1 um-quantized log of a stage the model matches exactly gets no model-error warning; an 80 Hz
mode or a one-sample delay of the logged input still does."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from helpers import DATA
from linmotor import scenarios
from linmotor.identify import identify_motion
from linmotor.plant.dynamics import FlexibleMode
from linmotor.sim import simulate

MODEL_ERROR = "the model leaves something out"


@pytest.fixture(scope="module")
def stage():
    return scenarios.load(str(DATA / "mystage.toml"), {"duration": 1.2})  # 1 um encoder, no noise


def _fit(s, variant):
    st = s.stage
    if variant == "mode":
        st = dataclasses.replace(st, plant=dataclasses.replace(st.plant, flexible=FlexibleMode(frequency=80.0,
                                                                                               damping=0.05)))
    r = simulate(st, s.controllers[0], s.reference, s.duration, s.options)
    u = r.u
    if variant == "delay":   # the input logged one sample before it acts
        u = np.concatenate(([u[0]], u[:-1]))
    return identify_motion(r.t, r.y, u, pitch=0.032, harmonics=2, units="N", kf=35.0)


def test_a_quantized_model_exact_log_is_not_model_error(stage):
    e = _fit(stage, "exact")
    assert e.quantum == pytest.approx(1e-6)
    assert e.residual_ratio < 1.5, e.residual_ratio
    assert not any(MODEL_ERROR in w for w in e.warnings), e.warnings
    assert e.mass == pytest.approx(2.4, rel=0.01)
    lo, hi = e.ci95["mass"]
    assert lo <= 2.4 <= hi


@pytest.mark.parametrize("variant", ["mode", "delay"])
def test_a_compliance_or_a_delay_is_still_model_error(stage, variant):
    e = _fit(stage, variant)
    assert e.residual_ratio > 3.0, e.residual_ratio
    assert any(MODEL_ERROR in w and "quantization" in w for w in e.warnings), e.warnings


def test_an_excitation_at_whole_encoder_steps_per_sample_is_warned_about(stage):
    from linmotor.identify.experiments import excitation_run

    for speeds, warned in (((0.1, 0.2), True), ((0.1063, 0.2091), False)):   # 10, 20 steps per sample; not whole
        r = excitation_run(stage.stage, stage.options, speeds=speeds, stroke=0.05)
        e = identify_motion(r.t, r.y, r.u, pitch=0.032, harmonics=2, units="N", kf=35.0)
        assert any("near whole encoder steps per sample" in w for w in e.warnings) == warned, (speeds, e.warnings)
        assert not any(MODEL_ERROR in w for w in e.warnings)
