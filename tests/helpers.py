"""Test helpers shared by the test files: an open-loop input-sequence controller, the
DCARC-like stage, the exact ZOH propagation, and the command-line runners (in-process, and as a
subprocess where signals, pipes, closed streams or entry points are the point)."""

from __future__ import annotations

import contextlib
import csv
import io
import json
import math
import os
import subprocess
import sys
from pathlib import Path
from typing import NamedTuple

import numpy as np
from numba import njit
from scipy.signal import cont2discrete

from linmotor.control import PIDFF
from linmotor.control.base import CompiledController, Controller
from linmotor.layout import Block, Layout, block
from linmotor.plant import CoggingHarmonics, Motor
from linmotor.reference import Sinusoid

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "tests" / "data"
KF = 69.0
ZERO_REF = Sinusoid(0.0, 1.0)
DCARC_REF = Sinusoid(0.15, 5.0, phase=-math.pi / 2, offset=0.15)


SEQUENCE = Layout("SequenceParams", "kx", "kv", Block("u"))
SEQUENCE_SIGNALS = Layout("SequenceSignals", "u_prev", "t", header=False)
_P, _G = SEQUENCE.at, SEQUENCE_SIGNALS.at


@njit(cache=True)
def sequence_step(k, t, y, v, ref, u_prev, p, s, sig):
    """u_k = u[k] + kx y_k + kv v_k; records u_prev and t."""
    sig[_G.u_prev] = u_prev
    sig[_G.t] = t
    return block(p, _P.u)[k] + p[_P.kx] * y + p[_P.kv] * v


class Sequence(Controller):
    """Applies a precomputed input sequence u[k], optionally plus state feedback kx y + kv v."""

    name = "sequence"

    def __init__(self, u, kx: float = 0.0, kv: float = 0.0):
        self.u = np.asarray(u, dtype=float)
        self.kx, self.kv = kx, kv

    def compile(self, ctx):
        u = np.zeros(ctx.n_samples)
        n = min(ctx.n_samples, self.u.size)
        u[:n] = self.u[:n]
        return CompiledController(sequence_step, SEQUENCE.pack(kx=self.kx, kv=self.kv, u=u), np.zeros(2),
                                  params_layout=SEQUENCE, signals_layout=SEQUENCE_SIGNALS)


def dcarc_motor() -> Motor:
    return Motor.from_normalized(0.1, 0.2, kf=KF)


def dcarc_cogging() -> CoggingHarmonics:
    amps = tuple(np.array([0.02, 0.04, 0.03, 0.006, 0.004]) * KF)
    return CoggingHarmonics(0.05, amps, (0.3, 1.0, 2.0, 0.7, 1.9))


def dcarc_pid() -> PIDFF:
    return PIDFF(kp=16000, kd=50, ki=300000, mass_ff=0.1, viscous_ff=0.2, coulomb_ff=0.1)


def zoh_propagate(motor: Motor, x0, u, Ts):
    m, b, kf = motor.total_mass, motor.viscous, motor.kf
    a = np.array([[0.0, 1.0], [0.0, -b / m]])
    bb = np.array([[0.0], [kf / m]])
    ad, bd, *_ = cont2discrete((a, bb, np.eye(2), np.zeros((2, 1))), Ts, method="zoh")
    x = np.zeros((u.size, 2))
    x[0] = x0
    for k in range(u.size - 1):
        x[k + 1] = ad @ x[k] + bd[:, 0] * u[k]
    return x


def command(*args) -> list:
    """The installed console script if present, else the module (same code)."""
    exe = Path(sys.executable).with_name("linmotor")
    if exe.exists():
        return [str(exe), *map(str, args)]
    return [sys.executable, "-m", "linmotor.cli", *map(str, args)]


class Ran(NamedTuple):
    """What a command did: ``rc, out, err = cli(...)`` or ``cli(...).returncode``."""

    returncode: int
    stdout: str
    stderr: str


def cli(*args, stdin: str | None = None, cwd=None) -> Ran:
    """The command in this process: (exit code, stdout, stderr); ``stdin`` is the text read by ``-``."""
    from linmotor import cli as command_line

    o, e = io.StringIO(), io.StringIO()
    old_stdin, old_cwd = sys.stdin, os.getcwd()
    try:
        if stdin is not None:
            sys.stdin = io.StringIO(stdin)
        if cwd is not None:
            os.chdir(cwd)
        with contextlib.redirect_stdout(o), contextlib.redirect_stderr(e):
            rc = command_line.main([str(a) for a in args])
    finally:
        sys.stdin = old_stdin
        os.chdir(old_cwd)
    return Ran(rc, o.getvalue(), e.getvalue())


def cli_process(*args, stdin: str | None = None, env: dict | None = None, cwd=ROOT,
                timeout: float = 300) -> Ran:
    """The command as a user runs it, ``python -m linmotor`` in a subprocess: (exit code, stdout, stderr)."""
    p = subprocess.run([sys.executable, "-m", "linmotor", *map(str, args)], input=stdin, capture_output=True,
                       text=True, timeout=timeout, env={**os.environ, **(env or {})}, cwd=cwd)
    return Ran(p.returncode, p.stdout, p.stderr)


def one_line_error(err: str) -> bool:
    """The form of every error: one line starting ``linmotor: error:``, no traceback."""
    return err.count("\n") == 1 and err.startswith("linmotor: error: ") and "Traceback" not in err


REPRODUCE_DURATION = "2"  # padob's tables are per period (2 s): its runs need one full period


def check_reproduction(out: Path, stdout: str, papers=("dcarc", "padob")):
    report = out / "report.html"
    assert report.is_file()
    html = report.read_text(encoding="utf-8")
    assert "data:image/png;base64," in html
    assert str(report.resolve()) in stdout and "e_max_um" in stdout
    records = json.loads((out / "metrics.json").read_text())
    assert records and all(k in records[0] for k in ("scenario", "controller", "e_max_um"))
    with open(out / "metrics.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == len(records)
    pngs = list(out.rglob("*.png"))
    assert pngs
    for png in pngs:
        assert png.with_suffix(".svg").is_file(), png
    assert not list(out.rglob("*.part"))
    for p in papers:
        assert f'id="{p}"' in html
