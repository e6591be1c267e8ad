"""Recovery of known stages by linmotor.identify, and the honesty of its 95 % intervals.

Prints the recovery table of docs/identify.md: for each stage, the relative error of M, B,
A_f, the bias error, the worst cogging amplitude and phase errors, from a simulated
closed-loop excitation run (motion) and from a blocked-force map (cogging), the position
noise each motion fit finds and its equation error against that noise's share, and the
empirical coverage of the 95 % intervals over many noise seeds.

    .venv/bin/python benchmarks/identify_recovery.py
"""

from __future__ import annotations

import math
import time

import numpy as np
from scipy.signal import welch

from linmotor import scenarios
from linmotor.plant.actuator import Actuator
from linmotor.identify import identify_cogging, identify_motion
from linmotor.identify.experiments import blocked_force_map, excitation_run
from linmotor.identify.motion import regression
from linmotor.identify.ols import ols
from linmotor.plant import CoggingHarmonics, ExternalForce, Friction, Motor, Plant
from linmotor.plant.sensors import Encoder
from linmotor.sim import SimOptions
from linmotor.plant.stage import Stage


def wrap(a):
    return (a + math.pi) % (2 * math.pi) - math.pi


def stage(motor, cog, fc, bias, enc):
    return Stage(Plant(motor, (cog, Friction(fc=fc)), ExternalForce(bias=bias)), enc, Actuator(u_max=10.0))


paper = scenarios.load("dcarc-case1-set1")
STAGES = {
    "DCARC paper plant (6.9 kg, 50 mm, 5 harm., 0.5 um)": (paper.stage, paper.options, {}, 3),
    "3 kg, 24 mm, 3 harm., 0.1 um, 10 kHz, delay 1": (
        stage(Motor(mass=3.0, viscous=8.0, kf=20.0), CoggingHarmonics(0.024, (1.2, 0.4, 0.15), (0.0, 0.8, 2.1)),
              6.0, 2.0, Encoder(resolution=0.1e-6, noise_std=0.05e-6, seed=3)),
        SimOptions(Ts=1e-4, substeps=4, delay=1), dict(stroke=0.1), 3),
    "14.5 kg, 60 mm, 2 harm., 1 um": (
        stage(Motor(mass=12.0, payload=2.5, viscous=30.0, kf=50.0), CoggingHarmonics(0.06, (3.0, 1.5), (1.1, -0.4)),
              15.0, -4.0, Encoder(resolution=1e-6, noise_std=0.2e-6, seed=5)),
        SimOptions(Ts=2e-4, substeps=4), dict(speeds=(0.05, 0.15, 0.3), stroke=0.25, accel=1.5), 2),
    "1.2 kg, 16 mm, harm. 1,3,4, 50 nm, 8 kHz": (
        stage(Motor(mass=1.2, viscous=2.0, kf=8.0), CoggingHarmonics(0.016, (0.5, 0.3, 0.2), (-1.0, 0.5, 2.5), (1, 3, 4)),
              1.5, 0.3, Encoder(resolution=50e-9, noise_std=20e-9, seed=9)),
        SimOptions(Ts=1.25e-4, substeps=4), dict(speeds=(0.05, 0.1, 0.2), stroke=0.08, accel=3.0), 4),
}


def motion_row(name, st, opt, exc, q):
    m = st.plant.motor
    cog = next(t for t in st.plant.forces if isinstance(t, CoggingHarmonics))
    fc = next(t for t in st.plant.forces if isinstance(t, Friction)).fc
    t0 = time.perf_counter()
    r = excitation_run(st, opt, **exc)
    t_sim = time.perf_counter() - t0
    t0 = time.perf_counter()
    e = identify_motion(r.t, r.y, r.u, pitch=cog.pitch, harmonics=q, units="N", kf=m.kf)
    t_id = time.perf_counter() - t0
    amps = dict(zip(cog.harmonics, cog.amplitudes))
    da = max(abs(e.cogging["amplitudes"][h - 1] / a - 1) for h, a in amps.items() if h <= q)
    dm = e.mass / m.total_mass - 1
    hm = 0.5 * (e.ci95["mass"][1] - e.ci95["mass"][0])
    NOISE[name] = (e.position_noise, e.residual_ratio, abs(e.mass - m.total_mass) / hm)
    if q < len(cog.harmonics):  # the same log with every harmonic fitted
        e_all = identify_motion(r.t, r.y, r.u, pitch=cog.pitch, harmonics=max(cog.harmonics), units="N", kf=m.kf)
        fr, P = welch(r.y - r.state[:, 0], fs=1.0 / opt.Ts, nperseg=4096)
        NOISE[name + f", {max(cog.harmonics)} harmonics fitted"] = (
            e_all.position_noise, e_all.residual_ratio,
            abs(e_all.mass - m.total_mass) / (0.5 * (e_all.ci95["mass"][1] - e_all.ci95["mass"][0])))
        QUANT[name] = P[fr < 50].mean() / P.mean()
    print(f"| {name} | motion ({r.t[-1]:.1f} s log) | {100 * dm:+.2f} % | {100 * (e.viscous / m.viscous - 1):+.2f} % | "
          f"{100 * (e.coulomb / fc - 1):+.2f} % | {e.bias - st.plant.external.bias:+.4f} N | {100 * da:.2f} % | - | - "
          f"| {t_sim:.2f} + {t_id:.2f} s |")


def cogging_row(name, st, seed=0):
    cog = next(t for t in st.plant.forces if isinstance(t, CoggingHarmonics))
    rng = np.random.default_rng(seed)
    x = np.arange(0.05, 0.38 + 1e-12, 1e-3)
    x = x + rng.uniform(-2e-4, 2e-4, x.size)
    x = x[(x < 0.15) | (x > 0.18)]  # a 30 mm gap
    f = blocked_force_map(st.plant, x, 0.05, seed)
    t0 = time.perf_counter()
    e = identify_cogging(x, f)
    t_id = time.perf_counter() - t0
    da = max(abs(e.amplitudes[h - 1] / a - 1) for h, a in zip(cog.harmonics, cog.amplitudes))
    dp = max(abs(wrap(e.phases[h - 1] - p)) for h, p in zip(cog.harmonics, cog.phases))
    print(f"| {name} | map, 0.05 N noise, jitter + gap | - | - | - | - | {100 * da:.2f} % | {dp:.4f} rad | "
          f"{100 * (e.pitch / cog.pitch - 1):+.3f} % (N = {len(e.harmonics)}) | {t_id:.2f} s |")


NOISE, QUANT = {}, {}
print("| stage | data | M | B | A_f | bias | cogging A (worst) | phase (worst) | pitch auto | time |")
print("|---|---|---|---|---|---|---|---|---|---|")
for name, (st, opt, exc, q) in STAGES.items():
    motion_row(name, st, opt, exc, q)
    cogging_row(name, st)
print("\nmotion: white position noise found in the log, equation error / the error that noise predicts")
for name, (sig, ratio, em) in NOISE.items():
    print(f"  {name}: {sig * 1e9:.1f} nm, ratio {ratio:.2f}; |M error| / M half-width {em:.2f}")
for name, v in QUANT.items():
    print(f"  {name}: measured minus true position, power spectrum below 50 Hz / its mean {v:.1f}")

# ---- coverage of the 95 % intervals --------------------------------------------------------
cog = CoggingHarmonics(0.04, (1.5, 0.8, 0.4), (0.7, -1.9, 2.6))
x = np.arange(0.02, 0.30 + 1e-12, 2e-3)
truth = {"pitch": 0.04, "A1": 1.5, "A2": 0.8, "A3": 0.4, "phi1": 0.7, "phi2": -1.9, "phi3": 2.6}
n = 400
noise = np.random.default_rng(11).standard_normal((n, x.size)) * 0.08
hits = dict.fromkeys(truth, 0)
for row in cog.force(x) + noise:
    e = identify_cogging(x, row, pitch="auto", harmonics=3)
    for k, v in truth.items():
        hits[k] += e.ci95[k][0] <= v <= e.ci95[k][1]
print(f"\nblocked-force map, {n} seeds: coverage of the 95 % intervals "
      + ", ".join(f"{k} {h / n:.3f}" for k, h in hits.items()))

st0 = STAGES["3 kg, 24 mm, 3 harm., 0.1 um, 10 kHz, delay 1"][0]
keys = ("mass", "viscous", "coulomb", "bias")
est, hw, hit = {k: [] for k in keys}, {k: [] for k in keys}, dict.fromkeys(keys, 0)
hw_std, hit_std = {k: [] for k in keys}, dict.fromkeys(keys, 0)
why, ratios = [], []
true = {"mass": 3.0, "viscous": 8.0, "coulomb": 6.0, "bias": 2.0}
n = 50
for s in range(n):
    st = Stage(st0.plant, Encoder(resolution=1e-6, noise_std=2e-6, seed=s), st0.actuator)
    r = excitation_run(st, SimOptions(Ts=2e-4, substeps=2, delay=1), speeds=(0.1, 0.2, 0.4), stroke=0.1, accel=4.0)
    e = identify_motion(r.t, r.y, r.u, pitch=0.024, harmonics=3, units="N", kf=20.0)
    ratios.append(e.residual_ratio)
    if s == 0:  # 1 of the 3 cogging harmonics fitted: model error beyond the noise
        e1 = identify_motion(r.t, r.y, r.u, pitch=0.024, harmonics=1, units="N", kf=20.0)
        held = all(e1.ci95[k][0] <= true[k] <= e1.ci95[k][1] for k in keys)
        mis = f"seed 0 fitted with 1 of 3 harmonics: ratio {e1.residual_ratio:.2f}, intervals hold the truth: {held}"
    # the standard covariance s^2 (X^T X)^-1 of the same rows, and what the equation error is made of
    X, y, names, info = regression(r.t, r.y, r.u * 20.0, pitch=0.024, harmonics=3)
    f = ols(X, y, names)
    Xt, yt, _, _ = regression(r.t, r.state[:, 0], r.u * 20.0, pitch=0.024, harmonics=3)
    Lf, Ts, rows = info["filter"], info["Ts"], info["rows"]
    dn = np.gradient(Lf(r.y - r.state[:, 0]), Ts)
    eM = 3.0 * np.gradient(dn, Ts)
    fr, P = welch(eM[info["moving"]], fs=1.0 / Ts, nperseg=2048)
    res = f.residuals
    why.append((f.residual_rms, np.sqrt(np.mean(eM[rows] ** 2)), np.sqrt(np.mean((8.0 * dn[rows]) ** 2)),
                ols(Xt, yt, names).residual_rms, *(np.corrcoef(res[:-k], res[k:])[0, 1] for k in (1, 2, 3)),
                P[(fr >= 20) & (fr < 80)].sum() / P.sum(), P[fr < 5].sum() / P.sum(), e.n_used, info["moving"].sum()))
    for k in keys:
        lo, hi = e.ci95[k]
        est[k].append(getattr(e, k))
        hw[k].append((hi - lo) / 2)
        hit[k] += lo <= true[k] <= hi
        j = names.index(k)
        hw_std[k].append(f.halfwidth[j])
        hit_std[k] += abs(f.theta[j] - true[k]) <= f.halfwidth[j]
w = np.mean(why, axis=0)
print(f"motion log (3 kg stage, 1 um encoder + 2 um noise), {n} seeds, mean: residual RMS {w[0]:.4f} N, "
      f"M L[n''] {w[1]:.4f} N, B L[n'] {w[2]:.4f} N, fit on the true position {w[3]:.4f} N; residual "
      f"autocorrelation at the row spacing {w[4]:+.2f} {w[5]:+.2f} {w[6]:+.2f}; power of M L[n''] 20-80 Hz "
      f"{w[7]:.3f}, below 5 Hz {w[8]:.4f}; {w[9]:.0f} rows fitted of {w[10]:.0f} moving")
for label, h_, c_ in (("standard s^2 (X^T X)^-1", hw_std, hit_std), ("noise propagated (identify_motion)", hw, hit)):
    print(f"  {label}: coverage " + ", ".join(f"{k} {c_[k] / n:.2f}" for k in keys)
          + "; half-width / (1.96 x seed-to-seed std) "
          + ", ".join(f"{k} {np.mean(h_[k]) / (1.96 * np.std(est[k], ddof=1)):.2f}" for k in keys))
bias_sd = ", ".join(f"{k} {(np.mean(est[k]) - true[k]) / np.std(est[k], ddof=1):+.2f}" for k in keys)
print(f"  mean error / seed-to-seed std: {bias_sd}; ratio (residual / noise's share) {min(ratios):.2f}-{max(ratios):.2f}")
print(f"  {mis}")
