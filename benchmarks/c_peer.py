"""linmotor's compiled loop against its C peer (benchmarks/c_peer/loop.c), at equal substeps.

The case is dcarc-case1-set1 with DCARC1 (rigid plant, 5-harmonic cogging, Karnopp Coulomb and
viscous friction, 0.5 um encoder, +-10 V), 10.1 s. linmotor prepares the run; the same numbers
(plant parameters, controller parameters, reference rows) are written to a file that the C
program reads, so both loops compute the same samples: the script checks that they agree
(``max |y_c - y_linmotor|``) before it compares their speed.

Two measures, each a ratio taken within one run of this script (so that the machine's load
affects both sides alike):

* wall time: the median of ``--repeats`` runs of linmotor's loop (``Result.info.sim_wall_s``:
  the call of the compiled ``run_loop``, its argument unboxing included) over the median of as
  many runs of the C loop (timed inside the C program, outputs allocated beforehand);
* instructions (when ``valgrind`` is installed): callgrind's instruction count of one run of
  each loop, instrumentation switched on just before and off just after it (for linmotor by a
  two-function C library called through ctypes around ``run_loop``): repeatable on a shared
  machine.

Run alone: ``python benchmarks/c_peer.py [--substeps 2 10] [--repeats 5] [--no-callgrind]``; it
prints one ``c_peer:`` line per substep count. bench_engine.py imports :func:`measure`.
"""

from __future__ import annotations

import argparse
import ctypes
import dataclasses
import os
import shutil
import statistics
import struct
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
SRC = HERE / "c_peer" / "loop.c"
SCENARIO, CONTROLLER = "dcarc-case1-set1", "DCARC1"
MAXH, NTH = 16, 4 + 2 * 8  # as in loop.c
CFLAGS = ["-O3", "-march=native", "-ffp-contract=off"]  # no -ffast-math: the same arithmetic as numba's
HAVE_CALLGRIND_H = Path("/usr/include/valgrind/callgrind.h").is_file()


def build(tmp: Path) -> Path:
    """Compile the C peer (gcc, or $CC) into ``tmp``; returns the executable."""
    cc = os.environ.get("CC", "gcc")
    exe = tmp / "loop"
    defs = ["-DWITH_CALLGRIND"] if HAVE_CALLGRIND_H else []
    subprocess.run([cc, *CFLAGS, *defs, "-o", str(exe), str(SRC), "-lm"], check=True)
    return exe


def _marker_lib(tmp: Path) -> ctypes.CDLL | None:
    """A library with cg_on() / cg_off(): callgrind's start / stop of instrumentation."""
    if not HAVE_CALLGRIND_H:
        return None
    c = tmp / "cgmark.c"
    c.write_text("#include <valgrind/callgrind.h>\n"
                 "void cg_on(void) { CALLGRIND_START_INSTRUMENTATION; }\n"
                 "void cg_off(void) { CALLGRIND_STOP_INSTRUMENTATION; }\n")
    so = tmp / "cgmark.so"
    subprocess.run([os.environ.get("CC", "gcc"), "-O2", "-shared", "-fPIC", "-o", str(so), str(c)], check=True)
    return ctypes.CDLL(str(so))


def prepared(substeps: int):
    """The prepared linmotor run of the case at ``substeps`` RK4 substeps per sample."""
    from linmotor import scenarios
    from linmotor.sim.engine import prepare

    sc = scenarios.load(SCENARIO)
    opt = dataclasses.replace(sc.options, substeps=substeps)
    return sc, prepare(sc.stage, sc.controller(CONTROLLER), sc.reference, sc.duration, opt)


def pack_case(prep) -> bytes:
    """The header of loop.c's ``Case`` and the reference rows, from a prepared run."""
    from linmotor.control.arc import PARAMS
    from linmotor.layout import block
    from linmotor.plant.forces import HARMONICS, HARMONIC_PAIR, KARNOPP, HARMONIC, KARNOPP_PARAMS
    from linmotor.plant.kernel import KF, M_TOTAL, TR, VISCOUS

    P = PARAMS.at
    stage, opt, cc, cp = prep.stage, prep.options, prep.cc, prep.cp
    plant = stage.plant
    ti, pf, p = cp.ti, cp.pf, cc.params
    codes = [int(r[TR.code]) for r in ti]
    if codes != [HARMONIC, KARNOPP] or cp.n_states != 2 or prep.fext.shape[0] != 1 or prep.noise.shape[0] != 1:
        raise SystemExit(f"c_peer: {SCENARIO} is no longer the case loop.c implements (terms {codes})")
    if p[P.regressor_desired] < 0.5 or p[P.integration_by_parts] > 0.5 or p[P.error_difference] > 0.5 \
            or p[P.robust] < 0.5 or p[P.friction_shape] != 0 or opt.delay != 0 or prep.vb.shape[0] != 1:
        raise SystemExit(f"c_peer: {CONTROLLER} is no longer the controller loop.c implements")
    oh, ok = int(ti[0, TR.offset]), int(ti[1, TR.offset])
    H, K = HARMONICS.at, KARNOPP_PARAMS.at
    nh = int(pf[oh + H.n])
    ab = np.zeros(2 * MAXH)
    ab[:2 * nh] = pf[oh + H.ab: oh + H.ab + HARMONIC_PAIR.size * nh]
    q = int(p[P.harmonics])
    nth = 4 + 2 * q

    def blk(name):
        out = np.zeros(NTH)
        b = block(p, getattr(P, name))
        if b.shape[0] != nth:
            raise SystemExit(f"c_peer: {name} has {b.shape[0]} entries, expected {nth}")
        out[:nth] = b
        return list(out)

    h = float(opt.Ts / opt.substeps)
    head = [prep.n, opt.substeps, opt.Ts, h, stage.encoder.resolution, stage.actuator.u_max, plant.x0, plant.v0,
            plant.x0 - opt.travel, plant.x0 + opt.travel, prep.fext[0],
            pf[M_TOTAL], pf[KF], pf[VISCOUS],
            pf[oh + H.w], nh, *ab,
            pf[ok + K.fc], pf[ok + K.fs], pf[ok + K.vs], pf[ok + K.b], pf[ok + K.dv], pf[ok + K.tau_stick],
            p[P.Ts], p[P.k1], p[P.ks1], p[P.epsilon], p[P.delta_d], p[P.sf_gain], p[P.omega], q, p[P.theta_M_norm],
            *blk("gamma"), *blk("theta0"), *blk("theta_min"), *blk("theta_max")]
    return struct.pack(f"<{len(head)}d", *map(float, head)) + np.ascontiguousarray(prep.ref, "<f8").tobytes()


def _linmotor_wall(substeps: int, repeats: int):
    """Median loop wall time of ``repeats`` runs of the case, and the first result (each run freshly
    prepared: the loop advances the controller's state in place)."""
    from linmotor.sim.engine import run

    walls, first = [], None
    for _ in range(repeats + 1):  # the first run warms the dispatcher
        res = run(prepared(substeps)[1])
        if first is None:
            first = res
        else:
            walls.append(res.info.sim_wall_s)
    return statistics.median(walls), first


def _c_run(exe: Path, case: Path, out: Path, repeats: int):
    r = subprocess.run([str(exe), str(case), str(out), str(repeats)], capture_output=True, text=True)
    if r.returncode != 0:
        raise SystemExit(f"c_peer: the C loop failed ({r.returncode}): {r.stderr.strip()}")
    n, wall = r.stdout.split()
    return int(n), float(wall)


def _callgrind_total(path: Path) -> int:
    """The instructions counted while instrumentation was on (the file's ``totals:`` line; its
    ``summary:`` line is written before instrumentation starts)."""
    totals = [int(ln.split()[1]) for ln in path.read_text().splitlines() if ln.startswith("totals:")]
    if not totals or totals[-1] <= 0:
        raise SystemExit(f"c_peer: no instruction count in {path}")
    return totals[-1]


_PY_CALLGRIND = r"""
import ctypes, dataclasses, sys
sys.path.insert(0, {here!r})
import c_peer
from linmotor.sim import loop as L
from linmotor.sim.engine import loop_inputs
lib = ctypes.CDLL({so!r})
li = loop_inputs(c_peer.prepared({substeps})[1])
L.run_loop(li.step, li.control, li.plant, li.sensor, li.limits, li.out)  # warm
li = loop_inputs(c_peer.prepared({substeps})[1])
lib.cg_on()
L.run_loop(li.step, li.control, li.plant, li.sensor, li.limits, li.out)
lib.cg_off()
"""


def callgrind_counts(exe: Path, case: Path, tmp: Path, substeps: int) -> tuple[int, int] | None:
    """Instruction counts (linmotor's loop, the C loop) of one run each, or None without valgrind."""
    vg = shutil.which("valgrind")
    lib = _marker_lib(tmp) if vg else None
    if lib is None:
        return None
    base = [vg, "--tool=callgrind", "--instr-atstart=no"]
    c_out = tmp / f"cg.c.{substeps}"
    subprocess.run([*base, f"--callgrind-out-file={c_out}", str(exe), str(case), str(tmp / "cg.bin"), "1",
                    "callgrind"], check=True, capture_output=True)
    py_out = tmp / f"cg.py.{substeps}"
    code = _PY_CALLGRIND.format(here=str(HERE), substeps=substeps, so=lib._name)
    r = subprocess.run([*base, f"--callgrind-out-file={py_out}", sys.executable, "-c", code], capture_output=True,
                       text=True)
    if r.returncode != 0:
        raise SystemExit(f"c_peer: linmotor's loop under callgrind failed ({r.returncode}): {r.stderr[-2000:]}")
    return _callgrind_total(py_out), _callgrind_total(c_out)


@dataclasses.dataclass
class PeerResult:
    substeps: int
    linmotor_s: float
    c_s: float
    ratio: float
    max_dy_m: float
    ir_linmotor: int | None = None
    ir_c: int | None = None

    @property
    def ir_ratio(self) -> float | None:
        return None if self.ir_c is None else self.ir_linmotor / self.ir_c


def measure(substeps=(2, 10), repeats: int = 5, callgrind: bool = True) -> list[PeerResult]:
    """Wall-time (and, with valgrind, instruction) ratios of linmotor's loop to the C peer."""
    out = []
    with tempfile.TemporaryDirectory(prefix="c-peer-") as d:
        tmp = Path(d)
        exe = build(tmp)
        for ns in substeps:
            sc, prep = prepared(ns)
            case = tmp / f"case{ns}.bin"
            case.write_bytes(pack_case(prep))
            lm_s, res = _linmotor_wall(ns, repeats)
            n, c_s = _c_run(exe, case, tmp / "out.bin", repeats)
            got = np.fromfile(tmp / "out.bin", "<f8")
            dy = float(np.max(np.abs(got[:n] - res.y)))
            if n != len(res.y) or not dy <= 1e-9:
                raise SystemExit(f"c_peer: the C loop does not compute linmotor's samples at {ns} substeps "
                                 f"({n} of {len(res.y)} samples, max |dy| = {dy:.3g} m)")
            pr = PeerResult(ns, lm_s, c_s, lm_s / c_s, dy)
            if callgrind:
                counts = callgrind_counts(exe, case, tmp, ns)
                if counts is not None:
                    pr.ir_linmotor, pr.ir_c = counts
            out.append(pr)
    return out


def line(r: PeerResult) -> str:
    ir = (f"ir_linmotor={r.ir_linmotor} ir_c={r.ir_c} ir_ratio={r.ir_ratio:.3f}" if r.ir_c is not None
          else "ir_ratio=na")
    return (f"c_peer: substeps={r.substeps} linmotor_s={r.linmotor_s:.5f} c_s={r.c_s:.5f} ratio={r.ratio:.3f} "
            f"{ir} max_dy_m={r.max_dy_m:.2e} load1={os.getloadavg()[0]:.2f}")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--substeps", type=int, nargs="+", default=[2, 10])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--no-callgrind", action="store_true")
    a = ap.parse_args(argv)
    print(f"c_peer: {SCENARIO} with {CONTROLLER}, gcc {' '.join(CFLAGS)}; load average {os.getloadavg()[0]:.2f}")
    for r in measure(a.substeps, a.repeats, not a.no_callgrind):
        print(line(r))
    return 0


if __name__ == "__main__":
    sys.exit(main())
