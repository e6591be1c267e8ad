"""Benchmark of the sampled-data engine on the DCARC-like stage (`make bench`).

Closed loop: PID with feedforward (DCARC paper eq (39): kp = 16000, kd = 50, ki = 300000,
M_ff = 0.1, B_ff = 0.2, Af_ff = 0.1 in volts) on Motor.from_normalized(0.1, 0.2, kf=69) with
5-harmonic cogging (pitch 0.05 m) and Karnopp Coulomb friction fc = 0.1*69 N, a 0.5 um
encoder, +-10 V saturation, Ts = 0.2 ms, reference 0.15 sin(5t - pi/2) + 0.15, 10 s.

Steps:
  1. the 10-substep reference run, the first call in the process: the cold time is the import
     of linmotor (where numba compiles, or loads from its on-disk cache, the functions declared
     with signatures, e.g. run_loop) plus this call; whether the cache was warm is printed;
  2. the benchmarked configuration, BENCH_SUBSTEPS RK4 steps per sample: the fewest substeps
     whose RMS tracking error is within 0.01 um of the 10-substep run (scan with --scan);
     the script exits 1 if that no longer holds;
  3. the median wall time of 5 warm runs of it, control steps per second, and for
     information the warm time with 10 substeps;
  4. the peer: the same closed loop with the 'solve_ivp' backend (DOP853, restarted at every
     sample) over 0.2 s, scaled to 10 s, and the ratio peer / warm.

  5. the C peer (benchmarks/c_peer.py, benchmarks/c_peer/loop.c, compiled with gcc here):
     dcarc-case1-set1 with DCARC1 in linmotor's loop and in C, at 2 and 10 substeps; the ratio
     of linmotor's loop time to the C loop's (median of 5 each), and, where valgrind is
     installed, the ratio of their callgrind instruction counts (``--no-callgrind`` skips it).

The last line is machine-readable:
``bench: warm_s=... cold_s=... steps_per_s=... peer=... peer_s=... ratio=... c_ratio=...
c_ratio_10=... c_ir_ratio=... c_ir_ratio_10=...``: ``c_ratio`` at 2 substeps, ``c_ratio_10`` at 10
(wall time), ``c_ir_ratio*`` the same by instruction count (``na`` without valgrind).
"""

from __future__ import annotations

import argparse
import math
import statistics
import sys
import time

import numba  # noqa: F401  (third-party imports are not part of the cold time)
import numpy as np
import scipy.integrate  # noqa: F401
import scipy.interpolate  # noqa: F401
import scipy.signal  # noqa: F401

_T_IMPORT = time.perf_counter()
from linmotor.plant.actuator import Actuator  # noqa: E402
from linmotor.control import PIDFF  # noqa: E402
from linmotor.control.pid import pid_step  # noqa: E402
from linmotor.plant import CoggingHarmonics, Friction, Motor, Plant  # noqa: E402
from linmotor.plant.kernel import rk4_interval  # noqa: E402
from linmotor.reference import Sinusoid  # noqa: E402
from linmotor.kernels import quantize
from linmotor.plant.sensors import Encoder  # noqa: E402
from linmotor.sim import SimOptions, simulate  # noqa: E402
from linmotor.sim import loop as _loop  # noqa: E402
from linmotor.plant.stage import Stage  # noqa: E402

IMPORT_S = time.perf_counter() - _T_IMPORT  # includes eager compilation / cache loads at import

KF = 69.0
TS = 2e-4
DURATION = 10.0
REF_SUBSTEPS = 10
BENCH_SUBSTEPS = 2  # fewest that keep the RMS within 0.01 um of 10 substeps with margin; 1 passes too (see --scan)
RMS_TOL_UM = 0.01
N_WARM = 5
PEER_DURATION = 0.2


def build():
    motor = Motor.from_normalized(0.1, 0.2, kf=KF)
    cog = CoggingHarmonics(
        0.05, tuple(np.array([0.02, 0.04, 0.03, 0.006, 0.004]) * KF), (0.3, 1.0, 2.0, 0.7, 1.9)
    )
    stage = Stage(Plant(motor, (cog, Friction(fc=0.1 * KF))), Encoder(0.5e-6), Actuator(10.0))
    ctrl = PIDFF(kp=16000, kd=50, ki=300000, mass_ff=0.1, viscous_ff=0.2, coulomb_ff=0.1)
    ref = Sinusoid(0.15, 5.0, phase=-math.pi / 2, offset=0.15)
    return stage, ctrl, ref


def timed(stage, ctrl, ref, duration, **kw):
    t0 = time.perf_counter()
    res = simulate(stage, ctrl, ref, duration, **kw)
    return time.perf_counter() - t0, res


def cache_state() -> str:
    """Which numba functions of the hot loop were loaded from the on-disk cache in this process.

    A function that was neither loaded nor compiled here (e.g. reached only through an already
    compiled caller) is shown as '-'.
    """
    funcs = {"run_loop": _loop.run_loop, "pid_step": pid_step, "rk4_interval": rk4_interval, "quantize": quantize}
    state, warm = [], True
    for name, f in funcs.items():
        stats = getattr(f, "stats", None)
        hits = sum(stats.cache_hits.values()) if stats else 0
        misses = sum(stats.cache_misses.values()) if stats else 0
        state.append(f"{name} " + ("miss (compiled)" if misses else "hit" if hits else "-"))
        warm = warm and not misses
    warm = warm and sum(_loop.run_loop.stats.cache_hits.values()) > 0
    return ("warm" if warm else "cold") + " (" + ", ".join(state) + ")"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--scan", action="store_true", help="print the RMS error for 1..10 substeps")
    ap.add_argument("--no-callgrind", action="store_true", help="skip the instruction counts of the C peer")
    args = ap.parse_args(argv)

    stage, ctrl, ref = build()
    n_steps = int(round(DURATION / TS))
    print(f"bench_engine: PIDFF on the DCARC-like stage, {DURATION:g} s at Ts = {TS * 1e3:g} ms "
          f"({n_steps} control steps), 0.5 um encoder, +-10 V")

    # 1. reference run, first call in the process; the cold time also counts importing
    #    linmotor, where numba compiles (or loads from its cache) functions with signatures
    first_s, r10 = timed(stage, ctrl, ref, DURATION, Ts=TS, substeps=REF_SUBSTEPS)
    cold_s = IMPORT_S + first_s
    rms10 = r10.metrics()["e_rms_um"]
    print(f"cold run ({REF_SUBSTEPS} substeps, first call in the process, includes compilation): {cold_s:.3f} s "
          f"= import of linmotor {IMPORT_S:.3f} s + first simulate() {first_s:.3f} s; "
          f"numba on-disk cache: {cache_state()}")

    if args.scan:
        for sub in range(1, REF_SUBSTEPS + 1):
            r = simulate(stage, ctrl, ref, DURATION, Ts=TS, substeps=sub)
            rms = r.metrics()["e_rms_um"]
            print(f"  scan: substeps={sub:2d} e_rms={rms:.5f} um diff={rms - rms10:+.5f} um "
                  f"max|dx|={np.max(np.abs(r.x - r10.x)) * 1e6:.4f} um")

    # 2. the benchmarked configuration must stay within RMS_TOL_UM of the reference run
    _, rb = timed(stage, ctrl, ref, DURATION, Ts=TS, substeps=BENCH_SUBSTEPS)
    rmsb = rb.metrics()["e_rms_um"]
    diff = rmsb - rms10
    print(f"RMS tracking error: {REF_SUBSTEPS} substeps {rms10:.5f} um, {BENCH_SUBSTEPS} substep(s) "
          f"{rmsb:.5f} um, difference {diff:+.5f} um (tolerance {RMS_TOL_UM} um); "
          f"max |x_{BENCH_SUBSTEPS} - x_{REF_SUBSTEPS}| = {np.max(np.abs(rb.x - r10.x)) * 1e6:.4f} um")
    if not abs(diff) <= RMS_TOL_UM:
        print(f"FAIL: {BENCH_SUBSTEPS} substep(s) is not within {RMS_TOL_UM} um RMS of {REF_SUBSTEPS} substeps",
              file=sys.stderr)
        return 1

    # 3. warm timings
    warm = []
    for _ in range(N_WARM):
        dt, r = timed(stage, ctrl, ref, DURATION, Ts=TS, substeps=BENCH_SUBSTEPS)
        if not np.array_equal(r.state, rb.state):
            print("FAIL: repeated runs are not bit-identical", file=sys.stderr)
            return 1
        warm.append(dt)
    warm_s = statistics.median(warm)
    steps_per_s = n_steps / warm_s
    print(f"warm ({BENCH_SUBSTEPS} substep(s)): median of {N_WARM} = {warm_s * 1e3:.2f} ms "
          f"(min {min(warm) * 1e3:.2f}, max {max(warm) * 1e3:.2f}; loop only {rb.info.sim_wall_s * 1e3:.2f} ms); "
          f"{steps_per_s:.3g} control steps/s")
    warm10 = statistics.median(timed(stage, ctrl, ref, DURATION, Ts=TS, substeps=REF_SUBSTEPS)[0]
                               for _ in range(N_WARM))
    print(f"for information: warm ({REF_SUBSTEPS} substeps): median of {N_WARM} = {warm10 * 1e3:.2f} ms "
          f"({n_steps / warm10:.3g} control steps/s)")

    # 4. the peer: solve_ivp restarted at every sample, simulated over PEER_DURATION and scaled
    opt = SimOptions(Ts=TS, backend="solve_ivp")
    peer_run_s, rp = timed(stage, ctrl, ref, PEER_DURATION, options=opt)
    scale = DURATION / PEER_DURATION
    peer_s = peer_run_s * scale
    m = len(rp.t)
    dx = np.max(np.abs(rp.x - r10.x[:m]))
    print(f"peer: the same closed loop with backend 'solve_ivp' (DOP853, rtol={opt.rtol:g}, atol={opt.atol:g}, "
          f"restarted every sample) simulated for {PEER_DURATION:g} s only, for time reasons: {peer_run_s:.3f} s, "
          f"scaled x{scale:g} to {DURATION:g} s = {peer_s:.1f} s (the first {PEER_DURATION:g} s start at rest, "
          f"so the scaling is an estimate); max |x_ivp - x_rk4({REF_SUBSTEPS})| over it = {dx * 1e6:.2e} um")
    ratio = peer_s / warm_s
    print(f"ratio peer / warm = {ratio:.0f}")

    # 5. the C peer at equal substeps
    import c_peer

    peers = {r.substeps: r for r in c_peer.measure((2, 10), repeats=N_WARM, callgrind=not args.no_callgrind)}
    for r in peers.values():
        print(c_peer.line(r))

    def ir(r):
        return "na" if r.ir_ratio is None else f"{r.ir_ratio:.3f}"

    print(f"bench: warm_s={warm_s:.6f} cold_s={cold_s:.4f} steps_per_s={steps_per_s:.0f} "
          f"peer=solve_ivp_DOP853_restarted_per_sample_{PEER_DURATION:g}s_scaled_to_{DURATION:g}s "
          f"peer_s={peer_s:.3f} ratio={ratio:.1f} c_ratio={peers[2].ratio:.3f} c_ratio_10={peers[10].ratio:.3f} "
          f"c_ir_ratio={ir(peers[2])} c_ir_ratio_10={ir(peers[10])}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
