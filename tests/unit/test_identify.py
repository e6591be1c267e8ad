"""Identification (linmotor.identify and the identify/experiment commands): recovery of
known stages from simulated experiments, interval coverage, separability warnings, bad input."""

from __future__ import annotations

import math

import numpy as np
import pytest

from linmotor.plant.actuator import Actuator
from linmotor.identify import dcarc_theta, identify_cogging, identify_motion
from linmotor.identify.experiments import blocked_force_map, excitation_run
from linmotor.plant import CoggingHarmonics, ExternalForce, Friction, Motor, Plant
from linmotor.plant.sensors import Encoder
from linmotor.sim import SimOptions
from linmotor.plant.stage import Stage


def wrap(a):
    return (a + math.pi) % (2 * math.pi) - math.pi


# ---- stages other than the papers' -------------------------------------------------------------

# (motor, cogging, coulomb, bias, encoder, options, excitation)
STAGE_A = dict(motor=Motor(mass=3.0, viscous=8.0, kf=20.0),
               cogging=CoggingHarmonics(0.024, (1.2, 0.4, 0.15), (0.0, 0.8, 2.1)), fc=6.0, bias=2.0,
               encoder=Encoder(resolution=0.1e-6, noise_std=0.05e-6, seed=3),
               options=SimOptions(Ts=1e-4, substeps=4, delay=1),
               exc=dict(speeds=(0.05, 0.1, 0.2, 0.4), stroke=0.1, accel=2.0))
STAGE_B = dict(motor=Motor(mass=12.0, payload=2.5, viscous=30.0, kf=50.0),
               cogging=CoggingHarmonics(0.06, (3.0, 1.5), (1.1, -0.4)), fc=15.0, bias=-4.0,
               encoder=Encoder(resolution=1e-6, noise_std=0.2e-6, seed=5),
               options=SimOptions(Ts=2e-4, substeps=4, delay=0),
               exc=dict(speeds=(0.05, 0.15, 0.3), stroke=0.25, accel=1.5))


def stage_of(d):
    plant = Plant(d["motor"], (d["cogging"], Friction(fc=d["fc"])), ExternalForce(bias=d["bias"]))
    return Stage(plant, d["encoder"], Actuator(u_max=10.0))


@pytest.mark.parametrize("d", [STAGE_A, STAGE_B], ids=["3kg-24mm-0.1um", "14.5kg-60mm-1um"])
def test_motion_recovery_from_closed_loop_log(d):
    res = excitation_run(stage_of(d), d["options"], **d["exc"])
    c = d["cogging"]
    m = d["motor"]
    est = identify_motion(res.t, res.y, res.u, pitch=c.pitch, harmonics=len(c.amplitudes), units="N", kf=m.kf)
    assert abs(est.mass / m.total_mass - 1) < 0.02
    assert abs(est.coulomb / d["fc"] - 1) < 0.05
    assert abs(est.viscous / m.viscous - 1) < 0.10
    assert abs(est.bias - d["bias"]) < max(0.1, 0.02 * d["fc"])
    for a_hat, a in zip(est.cogging["amplitudes"], c.amplitudes):
        assert abs(a_hat / a - 1) < 0.10
    assert est.warnings == ()  # several speeds, both directions: everything separable
    # the same log in the DCARC paper's normalized units is the SI estimate divided by kf
    est_v = identify_motion(res.t, res.y, res.u, pitch=c.pitch, harmonics=len(c.amplitudes), units="V")
    assert est_v.mass == pytest.approx(est.mass / m.kf, rel=1e-9)
    assert est_v.bias == pytest.approx(est.bias / m.kf, rel=1e-9)


def test_one_speed_cannot_separate_viscous_from_coulomb_and_says_so():
    d = STAGE_A
    res = excitation_run(stage_of(d), d["options"], speeds=(0.2,), stroke=0.3, accel=5.0)
    est = identify_motion(res.t, res.y, res.u, pitch=0.024, harmonics=3, units="N", kf=20.0)
    words = " ".join(est.warnings)
    assert "cannot separate the viscous coefficient B from the Coulomb level A_f" in words
    assert abs(est.correlation["viscous/coulomb"]) > 0.98


# ---- blocked-force maps ------------------------------------------------------------------------

MAPS = {
    # pitch 32 mm, harmonics 1, 3, 4 (none at 2), jittered positions with a gap
    "32mm-h134-gap": (CoggingHarmonics(0.032, (2.0, 1.2, 0.5), (0.4, -2.2, 1.3), (1, 3, 4)), 0.03, True),
    # like the paper's Fig. 2: the 2nd and 3rd harmonics dominate, the 1st is weak
    "50mm-h23-dominant": (CoggingHarmonics(0.05, (0.3, 2.5, 1.8), (2.9, -1.0, 0.2)), 0.05, False),
}


def map_of(cog, noise, irregular, seed=0, lo=0.05, hi=0.38):
    rng = np.random.default_rng(100 + seed)
    x = np.arange(lo, hi + 1e-12, 1e-3)
    if irregular:
        x = x + rng.uniform(-2e-4, 2e-4, x.size)
        x = x[(x < 0.15) | (x > 0.18)]
    plant = Plant(Motor(mass=1.0), (cog,))
    return x, blocked_force_map(plant, x, noise, seed)


@pytest.mark.parametrize("name", list(MAPS))
def test_cogging_recovery_from_blocked_force_map(name):
    cog, noise, irregular = MAPS[name]
    x, f = map_of(cog, noise, irregular)
    est = identify_cogging(x, f, pitch="auto", harmonics="auto")
    assert abs(est.pitch / cog.pitch - 1) < 0.005
    assert est.harmonics == tuple(range(1, max(cog.harmonics) + 1))  # BIC picks the highest present
    for h, a, ph in zip(cog.harmonics, cog.amplitudes, cog.phases):
        i = est.harmonics.index(h)
        assert abs(est.amplitudes[i] / a - 1) < 0.05
        assert abs(wrap(est.phases[i] - ph)) < 0.05
    for h in set(est.harmonics) - set(cog.harmonics):  # an absent harmonic: its weights' intervals hold 0
        for w in (f"a{h}", f"b{h}"):
            assert est.ci95[w][0] <= 0.0 <= est.ci95[w][1], (w, est.ci95[w])


@pytest.mark.slow
def test_interval_covers_the_truth_in_about_95_percent_of_50_seeds():
    cog = CoggingHarmonics(0.04, (1.5, 0.8, 0.4), (0.7, -1.9, 2.6))
    x = np.arange(0.02, 0.30 + 1e-12, 2e-3)
    clean = cog.force(x)
    noise = np.random.default_rng(7).standard_normal((50, x.size)) * 0.08
    truth = {"pitch": cog.pitch, "A1": 1.5, "A2": 0.8, "A3": 0.4, "phi1": 0.7, "phi2": -1.9, "phi3": 2.6}
    hits = {k: 0 for k in truth}
    for row in clean + noise:
        est = identify_cogging(x, row, pitch="auto", harmonics=3)
        for k, v in truth.items():
            lo, hi = est.ci95[k]
            hits[k] += lo <= v <= hi
    cover = {k: n / 50 for k, n in hits.items()}
    assert all(c >= 0.85 for c in cover.values()), cover
    pooled = sum(hits.values()) / (50 * len(hits))
    assert 0.88 <= pooled <= 0.99, cover  # honest, neither too narrow nor far too wide


def coverage_run(seed, harmonics=3):
    # a short closed-loop log (1.6 s) of the 3 kg stage with a 1 um encoder and 2 um noise
    st = Stage(stage_of(STAGE_A).plant, Encoder(resolution=1e-6, noise_std=2e-6, seed=seed), Actuator(u_max=10.0))
    r = excitation_run(st, SimOptions(Ts=2e-4, substeps=2, delay=1), speeds=(0.1, 0.2, 0.4), stroke=0.1, accel=4.0)
    return identify_motion(r.t, r.y, r.u, pitch=0.024, harmonics=harmonics, units="N", kf=20.0)


MOTION_TRUTH = {"mass": 3.0, "viscous": 8.0, "coulomb": 6.0, "bias": 2.0}


@pytest.mark.slow
def test_motion_intervals_cover_the_truth_over_50_seeds_of_encoder_noise():
    hits = dict.fromkeys(MOTION_TRUTH, 0)
    est, half = {k: [] for k in MOTION_TRUTH}, {k: [] for k in MOTION_TRUTH}
    for seed in range(50):
        e = coverage_run(seed)
        assert e.warnings == (), e.warnings
        # the white-noise level found in the log: 2 um of noise and a 1 um quantization step
        assert e.position_noise == pytest.approx(math.sqrt(2e-6**2 + 1e-6**2 / 12), rel=0.04)
        for k, v in MOTION_TRUTH.items():
            lo, hi = e.ci95[k]
            hits[k] += lo <= v <= hi
            est[k].append(getattr(e, k))
            half[k].append((hi - lo) / 2)
    assert all(n / 50 >= 0.85 for n in hits.values()), hits
    # honest, not grossly conservative: the half-width against the seed-to-seed spread
    ratio = {k: np.mean(half[k]) / (1.96 * np.std(est[k], ddof=1)) for k in MOTION_TRUTH}
    assert all(ratio[k] <= 2.0 for k in ("mass", "viscous", "coulomb")), (ratio, hits)


def test_model_error_beyond_the_noise_is_flagged_and_widens_the_intervals():
    # the stage has three cogging harmonics; fitting one leaves 0.55 N of cogging in the error
    e3, e1 = coverage_run(0), coverage_run(0, harmonics=1)
    assert e3.residual_ratio < 1.2 and e1.residual_ratio > 3.0
    assert any("times what the position noise" in w for w in e1.warnings), e1.warnings
    for k, v in MOTION_TRUTH.items():
        lo, hi = e1.ci95[k]
        assert lo <= v <= hi, (k, lo, hi)
        assert hi - lo > 3 * (e3.ci95[k][1] - e3.ci95[k][0])


def test_map_shorter_than_one_pitch_is_refused():
    x = np.arange(0.0, 0.03, 1e-3)
    with pytest.raises(ValueError, match="shorter than one pitch"):
        identify_cogging(x, np.sin(2 * np.pi * x / 0.05), pitch=0.05, harmonics=1)


# ---- DCARC theta_hat(0) suggestions ------------------------------------------------------------

def test_dcarc_theta_from_the_estimates_builds_the_preset():
    from linmotor.control import registry

    d = STAGE_A
    res = excitation_run(stage_of(d), d["options"], **d["exc"])
    est = identify_motion(res.t, res.y, res.u, pitch=0.024, harmonics=3, units="V")
    th = dcarc_theta(est, u_max=10.0)
    assert th["names"][:3] == ["M", "B", "Af"] and th["harmonics"] == 3
    assert th["theta0"][0] == pytest.approx(3.0 / 20.0, rel=0.02)
    assert all(lo < t0 < hi for lo, t0, hi in zip(th["theta_min"], th["theta0"], th["theta_max"]))
    assert th["theta_max"][-1] == pytest.approx(0.5)  # 5 % of the 10 V limit, as the paper's +-0.5
    c = registry.make("DCARC1", **{k: th[k] for k in ("theta0", "theta_min", "theta_max", "harmonics", "pitch",
                                                      "gamma", "ks1")})
    assert c.harmonics == 3


def test_a_map_of_noise_only_is_reported_as_undetermined():
    x = np.arange(0.0, 0.3, 1e-3)
    noise = np.random.default_rng(0).normal(0.0, 0.05, x.size)
    # the noise's largest "peak" is a period longer than half the map: refused, it is not determined
    with pytest.raises(ValueError, match="less than two periods of the pitch found"):
        identify_cogging(x, noise)
    est = identify_cogging(x, noise, pitch=0.05)
    assert any("no harmonic stands out" in w for w in est.warnings)
