"""``linmotor identify motion|cogging`` and ``linmotor experiment blocked-force|excitation``.

The commands read files, call :mod:`linmotor.identify` and print; nothing is written unless
every input was read and checked (bad input: exit 2, one line, no file). See docs/identify.md.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

from ..bounds import SPEED
from .common import UsageError, check_json_dest, check_outputs_apart, number, overrides, scenario_inputs
from .common import finite as _number
from .common import nonnegative as _nonneg
from .common import positive as _positive

DCARC_PRESETS = ("DCARC1", "DCARC2", "DCARC1-fast")


def _pitch(text):
    return "auto" if text == "auto" else _positive(text)


def _harmonics(text):
    if text == "auto":
        return "auto"
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is invalid: accepted is an integer >= 1 or auto") from None
    if not 1 <= n <= 100:  # a magnet pitch has a few harmonics of any size (the basis (38) of the paper has 3)
        raise argparse.ArgumentTypeError(f"{text!r} is invalid: accepted is an integer from 1 to 100 or auto")
    return n


def _motion_harmonics(text):
    if text == "auto":
        raise argparse.ArgumentTypeError("'auto' is invalid: accepted is an integer from 1 to 100 (the number of "
                                         "cogging harmonics fitted; auto is for identify cogging)")
    return _harmonics(text)


_noise = number("a force-sensor noise std from 0 to 1e6 N", lambda v: 0 <= v <= 1e6)


def _seed(text):
    try:
        n = int(text)
    except ValueError:
        n = -1
    if n < 0:
        raise argparse.ArgumentTypeError(f"{text!r} is invalid: accepted is an integer >= 0")
    return n


_speed = number("a finite speed in m/s from -1000 to 1000", lambda v: abs(v) <= SPEED)


def _speeds(text):
    try:
        v = [float(s) for s in text.split(",")]  # an empty entry ("0.1,,0.2") is a missing value
    except ValueError:
        v = []
    if not v or not all(math.isfinite(s) and s > 0 for s in v):
        raise argparse.ArgumentTypeError(f"{text!r} is invalid: accepted is a comma-separated list of speeds > 0 [m/s]")
    return v


# ---- reading -----------------------------------------------------------------------------

def _read_table(path: str, columns: dict, what: str):
    """Named numeric columns of a CSV file: {role: array}. UsageError for every bad case."""
    import numpy as np
    import pandas as pd

    from ..files import check_input_file

    try:
        p = check_input_file(path, f"a CSV file of {what}")
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    try:
        df = pd.read_csv(p, skipinitialspace=True, comment="#", index_col=False)  # a trailing comma: no index
    except (pd.errors.EmptyDataError, pd.errors.ParserError, UnicodeDecodeError, OSError) as exc:
        from ..files import csv_error

        raise UsageError(csv_error(path, exc, f"a CSV file of {what}")) from None
    df.columns = [str(c).strip() for c in df.columns]
    heads = list(df.columns)

    def numeric(s):
        try:
            float(s)
            return True
        except ValueError:
            return False

    from ..files import csv_duplicate

    first = ""
    with open(p, encoding="utf-8", errors="replace") as fh:
        for line in fh:
            if line.strip() and not line.lstrip().startswith("#"):
                first = line
                break
    fields = [c.strip() for c in first.split(",")]
    dup = csv_duplicate(p)
    if dup is not None:
        raise UsageError(f"{path}: column {dup!r} appears twice in the header: accepted is a CSV whose columns "
                          "have distinct names")
    if fields and all(numeric(c) for c in fields):
        raise UsageError(f"{path}: the first row is numbers, not column names: accepted is a CSV whose first row "
                          f"names the columns ({', '.join(columns.values())})")
    out = {}
    for role, col in columns.items():
        if col not in df.columns:
            raise UsageError(f"{path}: column {col!r} ({role}) is missing: the file has {', '.join(heads) or 'none'}; "
                              f"name the {role} column with --{role} NAME")
        s = pd.to_numeric(df[col], errors="coerce")
        bad = s.isna().to_numpy()
        if bad.any():
            i = int(np.argmax(bad))
            raw = df[col].iloc[i]
            raw = float(raw) if isinstance(raw, (int, float, np.number)) else str(raw)
            raise UsageError(f"{path}: row {i + 2}, column {col!r}: {raw!r} is not a number: accepted are finite "
                              "numbers in every row (remove or fill the row)")
        a = s.to_numpy(dtype=float)
        if not np.all(np.isfinite(a)):
            i = int(np.argmax(~np.isfinite(a)))
            raise UsageError(f"{path}: row {i + 2}, column {col!r}: {float(a[i])!r} is not finite: accepted are "
                             "finite numbers")
        out[role] = a
    if len(df) == 0:
        raise UsageError(f"{path}: has no data rows")
    return out


def _read_log(args):
    """(t, x, u, meta) from a CSV log or a linmotor result .npz."""
    p = Path(args.data)
    if p.suffix == ".npz":
        if not p.is_file():
            raise UsageError(f"{args.data}: no such file")
        from ..sim.result import Result

        try:
            r = Result.load(p)
        except Exception as exc:  # noqa: BLE001 - any unreadable archive is bad input
            raise UsageError(f"{args.data}: not a linmotor result (.npz written by linmotor run --out): "
                              f"{' '.join(str(exc).split())[:120]}") from None
        return r.t, r.y, r.u, {"u_max": r.info.u_max, "resolution": r.info.resolution}
    cols = _read_table(args.data, {"time": args.time, "position": args.position, "input": args.input},
                       "time, position and input")
    flagged = []
    with open(args.data, encoding="utf-8", errors="replace") as fh:  # the header a linmotor experiment wrote
        for line in fh:
            if not line.startswith("#"):
                break
            if line.startswith("# warning: "):
                flagged.append(line[len("# warning: "):].strip())
    return cols["time"], cols["position"], cols["input"], ({"flagged": flagged} if flagged else {})


def _check_dest(opt: str, dest: str | None, allow_stdout: bool = True):
    if dest == "-" and not allow_stdout:
        raise UsageError(f"{opt} -: is invalid here: accepted is a file path")
    check_json_dest(dest, opt)  # the same checks as every output of the command


def _written_through(dest: str) -> bool:
    """Whether ``dest`` is a device or FIFO (written through, never replaced)."""
    import os
    import stat

    try:
        return not stat.S_ISREG(os.stat(dest).st_mode) and not stat.S_ISDIR(os.stat(dest).st_mode)
    except OSError:
        return False


def _write_text(dest: str, text: str):
    from ..files import atomic_write

    if dest == "-":
        sys.stdout.write(text)
        sys.stdout.flush()
        return
    with atomic_write(Path(dest)) as f:
        f.write(text)


def _json_text(obj) -> str:
    import json

    from ..files import json_safe

    return json.dumps(json_safe(obj), indent=2) + "\n"


def _scenario_text(text: str, dest: str) -> str:
    """``text`` (a scenario's TOML), checked by loading it exactly as `linmotor run` would."""
    import tempfile

    from .. import scenarios

    with tempfile.TemporaryDirectory() as d:
        f = Path(d) / "scenario.toml"
        f.write_text(text, encoding="utf-8")
        try:
            scenarios.load(str(f))
        except scenarios.ScenarioError as exc:
            raise UsageError(f"--scenario-out {dest}: the updated scenario is not valid: "
                              f"{str(exc).split(': ', 1)[-1]}") from None
    return text


def _base(args):
    """The validated configuration of --base (a file or built-in name), or None without
    --scenario-out; --scenario-out without --base is refused."""
    from .. import scenarios

    if args.scenario_out is None:
        if args.base is not None:
            raise UsageError(f"--base {args.base}: is used only with --scenario-out NEW.toml (the scenario it writes)")
        return None
    if args.base is None:
        raise UsageError(f"--scenario-out {args.scenario_out}: needs --base SCENARIO (a file or built-in name), the "
                          "scenario whose plant values the fit replaces; everything else is kept from it")
    cfg, _ = scenarios.load_config(args.base)  # ScenarioError names the file and key
    return cfg


def _fmt(v, lo=None, hi=None, unit=""):
    s = f"{v:12.6g}"
    if lo is not None:
        s += f"   [{lo:.6g}, {hi:.6g}]"
    return s + (f"  {unit}" if unit else "")


def _warn(msg: str):
    print(f"linmotor: warning: {' '.join(msg.split())}", file=sys.stderr)


# ---- identify motion -----------------------------------------------------------------------

def cmd_identify_motion(args) -> int:
    from ..identify import identify_motion
    from ..identify.suggest import dcarc_params, dcarc_theta
    from ..scenarios.update import render, with_motion

    _check_dest("--json", args.json)
    _check_dest("--scenario-out", args.scenario_out, allow_stdout=False)
    if args.controller and args.controller not in DCARC_PRESETS:
        raise UsageError(f"--controller {args.controller!r} is invalid: accepted is one of {', '.join(DCARC_PRESETS)}")
    if args.harmonics is not None and args.pitch is None:
        raise UsageError("--harmonics needs --pitch P (the cogging basis is harmonics of the magnet pitch)")
    check_outputs_apart([("--json", args.json), ("--scenario-out", args.scenario_out)],
                        [("log", args.data), *(scenario_inputs(args.base) if args.scenario_out and args.base else [])])
    base = _base(args)
    t, x, u, meta = _read_log(args)
    kf = 1.0 if args.kf is None else args.kf
    try:
        est = identify_motion(t, x, u, pitch=args.pitch, harmonics=args.harmonics or 3, units=args.units,
                              kf=kf, cutoff=args.cutoff, min_speed=args.min_speed,
                              input_timing=args.input_timing, resolution=meta.get("resolution"))
    except ValueError as exc:
        raise UsageError(f"{args.data}: {exc}") from None
    u_max = args.u_max if args.u_max is not None else meta.get("u_max")
    if u_max is None and base is not None:
        u_max = base.actuator.u_max
    rec = est.to_json()
    theta = None
    if args.controller:
        theta = dcarc_theta(est, u_max, args.controller)
        rec["dcarc"] = {"controller": args.controller, **{k: theta[k] for k in
                        ("names", "theta0", "theta_min", "theta_max", "harmonics", "pitch", "gamma", "ks1", "k1")}}
    scen_text, scen_notes = None, []
    if base is not None:
        ctrl = (args.controller, dcarc_params(est, u_max, args.controller)) if args.controller else None
        try:
            data, replaced, scen_notes = with_motion(base, est, ctrl)
        except ValueError as exc:
            raise UsageError(f"--scenario-out {args.scenario_out}: {exc}") from None
        data["name"] = _name(args.scenario_out, data["name"])
        scen_text = _scenario_text(render(data, "identify motion", Path(args.data).name, f"Scenario {args.base}",
                                          replaced, scen_notes), args.scenario_out)
    # everything is checked: print and write
    out = sys.stderr if args.json == "-" else sys.stdout
    uf = "N" if est.units == "N" else "V"
    units = {"mass": "kg" if uf == "N" else "V/(m/s^2)", "viscous": f"{uf}/(m/s)", "coulomb": uf, "bias": uf}
    print(f"{args.data}: {est.n_rows} rows, {est.n_used} used (Ts {est.Ts:g} s, zero-phase low-pass "
          f"{est.cutoff:g} Hz); units {est.units}" + (f", kf {est.kf:g} N/V" if est.units == "N" else ""), file=out)
    print(f"  {'parameter':<10}{'estimate':>12}   95 % interval", file=out)
    for k in ("mass", "viscous", "coulomb", "bias"):
        lo, hi = est.ci95[k]
        print(f"  {k:<10}{_fmt(getattr(est, k), lo, hi, units[k])}", file=out)
    if est.cogging:
        print(f"  cogging: pitch {est.cogging['pitch']:g} m (given)", file=out)
        for h, a, p in zip(est.cogging["harmonics"], est.cogging["amplitudes"], est.cogging["phases"]):
            la, ha = est.ci95[f"A{h}"]
            lp, hp = est.ci95[f"phi{h}"]
            print(f"    h={h}: A {a:.6g} [{la:.6g}, {ha:.6g}] {uf}, phi {p:+.4f} [{lp:+.4f}, {hp:+.4f}] rad", file=out)
    print(f"  residual RMS {est.residual_rms:.4g} {uf}; condition number {est.condition_number:.4g} "
          "(column-normalized regression)", file=out)
    q = f", quantization step {est.quantum * 1e9:.4g} nm" if est.quantum else ""
    print(f"  position noise {est.position_noise * 1e9:.4g} nm RMS (from the log){q}; the residual is "
          f"{est.residual_ratio:.3g} x their share", file=out)
    if theta is not None:
        print(f"  {args.controller} (input units, theta = [{', '.join(theta['names'])}]):", file=out)
        for key in ("theta0", "theta_min", "theta_max"):
            print(f"    {key:<9} = [{', '.join(f'{v:.5g}' for v in theta[key])}]", file=out)
        print(f"    harmonics = {theta['harmonics']}, pitch = {theta['pitch']:g}, ks1 = {theta['ks1']:.4g}",
              file=out)
    if "u_max" in meta and args.units == "N" and args.kf is None:
        _warn("a linmotor result's input is in volts and no --kf was given: the estimates are per volt, "
              "not SI (give --kf K in N/V, or --units V)")
    flagged = [f"the log is flagged: {w}" for w in meta.get("flagged", [])]
    for w in flagged + list(est.warnings):
        _warn(w)
    rec["warnings"] = flagged + list(est.warnings)
    if args.json:
        _write_text(args.json, _json_text(rec))
    _write_scenario(args, scen_text, scen_notes)
    return 0


def _name(dest: str, fallback: str) -> str:
    """The written scenario's name: the file's stem when it is a valid scenario name."""
    import re

    from ..scenarios.schema import NAME

    stem = Path(dest).stem
    return stem if re.fullmatch(NAME, stem) else fallback


def _write_scenario(args, text, notes):
    if text is None:
        return
    _write_text(args.scenario_out, text)
    for n in notes:   # a value the scenario could not take as estimated: a warning, even with -q
        if " converted from " not in n:
            _warn(f"--scenario-out {args.scenario_out}: {n}")
    if not args.quiet:
        extra = "".join(f"; {n}" for n in notes if " converted from " in n)
        print(f"wrote {args.scenario_out}: {args.base} with the identified values{extra} "
              f"(run it: linmotor run {args.scenario_out})", file=sys.stderr)


# ---- identify cogging ----------------------------------------------------------------------

def cmd_identify_cogging(args) -> int:
    from ..identify import identify_cogging
    from ..scenarios.update import render, with_cogging

    _check_dest("--json", args.json)
    _check_dest("--scenario-out", args.scenario_out, allow_stdout=False)
    check_outputs_apart([("--json", args.json), ("--scenario-out", args.scenario_out)],
                        [("map", args.map), *(scenario_inputs(args.base) if args.scenario_out and args.base else [])])
    base = _base(args)
    cols = _read_table(args.map, {"position": args.position, "force": args.force}, "positions and forces")
    try:
        est = identify_cogging(cols["position"], cols["force"], pitch=args.pitch, harmonics=args.harmonics)
    except ValueError as exc:
        raise UsageError(f"{args.map}: {exc}") from None
    scen_text, scen_notes = None, []
    if base is not None:
        data, replaced, scen_notes = with_cogging(base, est)
        data["name"] = _name(args.scenario_out, data["name"])
        data["description"] = f"{args.base} with the cogging identified from {Path(args.map).name}"
        scen_text = _scenario_text(render(data, "identify cogging", Path(args.map).name, f"Scenario {args.base}",
                                          replaced, scen_notes), args.scenario_out)
    out = sys.stderr if args.json == "-" else sys.stdout
    print(f"{args.map}: {est.n_rows} rows over {cols['position'].min():g} .. {cols['position'].max():g} m", file=out)
    pci = est.ci95.get("pitch")
    print(f"  pitch {est.pitch:.6g} m" + (f" [{pci[0]:.6g}, {pci[1]:.6g}]" if pci else "") + f" ({est.pitch_rule})",
          file=out)
    print(f"  harmonics 1..{len(est.harmonics)} ({est.harmonics_rule})", file=out)
    for h, a, p in zip(est.harmonics, est.amplitudes, est.phases):
        la, ha = est.ci95[f"A{h}"]
        lp, hp = est.ci95[f"phi{h}"]
        print(f"    h={h}: A {a:.6g} [{la:.6g}, {ha:.6g}] N, phi {p:+.4f} [{lp:+.4f}, {hp:+.4f}] rad", file=out)
    print(f"  offset {est.offset:.4g} N; residual RMS {est.residual_rms:.4g} N; condition number "
          f"{est.condition_number:.4g}", file=out)
    for w in est.warnings:
        _warn(w)
    if args.json:
        _write_text(args.json, _json_text(est.to_json()))
    _write_scenario(args, scen_text, scen_notes)
    return 0


# ---- experiments -----------------------------------------------------------------------------

def _load_scenario(args):
    from .. import scenarios

    return scenarios.load(args.scenario, overrides(args.set))


def cmd_blocked_force(args) -> int:
    from ..identify.experiments import blocked_force_map, map_positions

    _check_dest("--out", args.out)
    s = _load_scenario(args)
    check_outputs_apart([("--out", args.out)], scenario_inputs(args.scenario, s))
    if abs(args.stop - args.start) / args.step > 10_000_000:
        raise UsageError(f"--step {args.step:g} is invalid for --start {args.start:g} --stop {args.stop:g}: accepted is "
                          "at most 1e7 map points (a force sensor reads at most a few thousand)")
    try:
        x = map_positions(args.start, args.stop, args.step)
    except ValueError as exc:
        raise UsageError(f"--start/--stop/--step: {exc}") from None
    f = blocked_force_map(s.stage.plant, x, args.noise, args.seed)
    lines = [f"# blocked-force map of {s.name}: force [N] holding the mover at zero input; "
             f"sensor noise {args.noise:g} N, seed {args.seed}", "position,force"]
    lines += [f"{a:.9g},{b:.9g}" for a, b in zip(x, f)]
    _write_text(args.out, "\n".join(lines) + "\n")
    if args.out != "-" and not args.quiet:
        print(f"wrote {args.out}: {x.size} positions {x[0]:g} .. {x[-1]:g} m", file=sys.stderr)
    return 0


def cmd_excitation(args) -> int:
    import dataclasses

    import numpy as np

    from ..identify.experiments import excitation_run
    from ..sim import SimulationDiverged

    _check_dest("--out", args.out)
    _check_dest("--npz", args.npz, allow_stdout=False)
    if args.npz is not None and not args.npz.endswith(".npz") and not _written_through(args.npz):
        raise UsageError(f"--npz {args.npz}: is invalid: accepted is a file name ending in .npz (a result "
                         "archive; another name would be changed to end in .npz) or a device such as /dev/null")
    s = _load_scenario(args)
    check_outputs_apart([("--out", args.out), ("--npz", args.npz)], scenario_inputs(args.scenario, s))
    stage = s.stage
    x0, travel = float(stage.plant.x0), float(s.options.travel)
    if not abs(x0 + args.stroke) < travel:
        raise UsageError(f"--stroke {args.stroke:g} is invalid for {s.name}: the moves from x0 = {x0:g} m would leave "
                         f"the travel range [-{travel:g}, {travel:g}] m (sim.travel); accepted is a stroke below "
                         f"{travel - x0:g} m")
    if args.seed is not None:
        stage = dataclasses.replace(stage, encoder=dataclasses.replace(stage.encoder, seed=args.seed))
    try:
        r = excitation_run(stage, s.options, speeds=args.speeds, stroke=args.stroke, accel=args.accel,
                           bandwidth=args.bandwidth)
    except SimulationDiverged as exc:
        from ..errors import RunFailed

        raise RunFailed(f"excitation of {s.name}: {exc} (the PID loop at --bandwidth {args.bandwidth:g} Hz does not "
                        "hold the stage: lower --bandwidth, --accel or --speeds)") from None
    except ValueError as exc:
        raise UsageError(f"experiment excitation with --speeds {','.join(f'{v:g}' for v in args.speeds)} --stroke "
                         f"{args.stroke:g} --accel {args.accel:g}: {exc}") from None
    sat = float(np.mean(np.abs(r.u_cmd) >= stage.actuator.u_max))
    from ..report.records import input_unit

    unit = input_unit(stage.plant.motor.kf)
    flags = []
    e_max = float(np.max(np.abs(r.state[:, 0] - r.ref[:, 0])))
    moved = float(np.ptp(r.y))
    if not (e_max < 0.5 * args.stroke and moved > 0.5 * args.stroke):
        flags.append(f"loop: the stage did not follow the excitation (max tracking error {e_max:.3g} m, travel "
                     f"{moved:.3g} m, for moves of {args.stroke:g} m): the loop is unstable or far too slow at "
                     f"--bandwidth {args.bandwidth:g} Hz, and the log does not show the stage's own dynamics")
    if sat > 0.001:
        flags.append(f"saturation: the input saturated in {100 * sat:.1f} % of the samples: lower --accel or --speeds")
    lines = [f"# excitation run of {s.name}: measured position x [m], applied input u [{unit}] (held over "
             f"[t, t+Ts)); speeds {','.join(f'{v:g}' for v in args.speeds)} m/s, stroke {args.stroke:g} m",
             *[f"# warning: {w}" for w in flags], "t,x,u"]
    lines += [f"{a:.9g},{b:.12g},{c:.9g}" for a, b, c in zip(r.t, r.y, r.u)]
    _write_text(args.out, "\n".join(lines) + "\n")
    if args.npz:
        r.save(args.npz)
    for w in flags:
        _warn(w)
    if args.out != "-" and not args.quiet:
        print(f"wrote {args.out}: {r.t.size} samples, {r.t[-1]:.3g} s, max |u| {np.max(np.abs(r.u)):.3g} {unit}",
              file=sys.stderr)
    return 0


# ---- parsers ---------------------------------------------------------------------------------

#: the subcommands :func:`register` adds
COMMANDS = ("identify", "experiment")


def register(sub) -> None:
    """Add ``identify`` and ``experiment`` to the ``linmotor`` subparsers."""
    p = sub.add_parser("identify", help="identify a stage from a logged run or a blocked-force map (docs/identify.md)")
    isub = p.add_subparsers(dest="what", metavar="WHAT", required=True, parser_class=type(p))

    m = isub.add_parser("motion", help="M, B, A_f, bias (and cogging) by least squares from a logged run")
    m.add_argument("data", metavar="DATA.csv|RESULT.npz")
    m.add_argument("--time", default="t", metavar="COL", help="time column [s] (default t)")
    m.add_argument("--position", default="x", metavar="COL", help="measured position column [m] (default x)")
    m.add_argument("--input", default="u", metavar="COL", help="applied input column (default u)")
    m.add_argument("--pitch", type=_positive, metavar="P", help="magnet pitch [m]: fit the cogging harmonics too")
    m.add_argument("--harmonics", type=_motion_harmonics, metavar="N", help="cogging harmonics 1..N (default 3)")
    m.add_argument("--units", choices=("N", "V"), default="N",
                   help="N: SI estimates (input times --kf); V: per volt, the DCARC paper's normalized units")
    m.add_argument("--kf", type=_positive, metavar="K",
                   help="force constant [N/V] (default 1: the input column is a force)")
    m.add_argument("--cutoff", type=_positive, metavar="HZ",
                   help="zero-phase low-pass cut-off [Hz] (default min(50, fs/20))")
    m.add_argument("--min-speed", type=_nonneg, metavar="V",
                   help="drop rows slower than this [m/s] (default 2 %% of the peak speed)")
    m.add_argument("--input-timing", choices=("hold", "sample"), default="hold",
                   help="hold: the input is held over [t, t+Ts) (a DAC; default); sample: it acts at t")
    m.add_argument("--controller", metavar="PRESET", help="print theta_hat(0), theta_min, theta_max for "
                   + "/".join(DCARC_PRESETS))
    m.add_argument("--u-max", type=_positive, metavar="U",
                   help="input limit (input units) for the d_n bounds and the scenario (default: the result's "
                   "actuator limit, else the log's peak input)")
    m.add_argument("--json", metavar="FILE", help="write the estimates as JSON (- for stdout)")
    m.add_argument("--scenario-out", metavar="FILE.toml", help="write --base with its mass, viscous, Coulomb, bias "
                   "(and cogging, with --pitch) replaced by the identified values")
    m.add_argument("--base", metavar="FILE|NAME", help="the scenario --scenario-out updates (required with it)")
    m.add_argument("-q", "--quiet", action="store_true", help="no notes on stderr")
    m.set_defaults(func=cmd_identify_motion)

    c = isub.add_parser("cogging", help="pitch, amplitudes and phases from a blocked-force map")
    c.add_argument("map", metavar="MAP.csv")
    c.add_argument("--position", default="position", metavar="COL", help="position column [m] (default position)")
    c.add_argument("--force", default="force", metavar="COL", help="force column [N] (default force)")
    c.add_argument("--pitch", type=_pitch, default="auto", metavar="P|auto", help="magnet pitch [m] or auto (default)")
    c.add_argument("--harmonics", type=_harmonics, default="auto", metavar="N|auto",
                   help="harmonics 1..N or auto (BIC; default)")
    c.add_argument("--json", metavar="FILE", help="write the estimates as JSON (- for stdout)")
    c.add_argument("--scenario-out", metavar="FILE.toml", help="write --base with its cogging replaced by the identified")
    c.add_argument("--base", metavar="FILE|NAME", help="the scenario --scenario-out updates (required with it)")
    c.add_argument("-q", "--quiet", action="store_true", help="no notes on stderr")
    c.set_defaults(func=cmd_identify_cogging)

    p = sub.add_parser("experiment", help="simulated identification experiments on a scenario's stage (CSV)")
    esub = p.add_subparsers(dest="what", metavar="WHAT", required=True, parser_class=type(p))
    b = esub.add_parser("blocked-force", help="the DCARC paper's Fig. 2 test: force to hold the mover at zero input")
    b.add_argument("scenario", metavar="FILE|NAME")
    b.add_argument("--start", type=_number, default=0.05, metavar="X", help="first position [m] (default 0.05)")
    b.add_argument("--stop", type=_number, default=0.38, metavar="X", help="last position [m] (default 0.38)")
    b.add_argument("--step", type=_positive, default=0.001, metavar="DX", help="spacing [m] (default 0.001)")
    b.add_argument("--noise", type=_noise, default=0.05, metavar="N", help="force-sensor noise std [N] (default 0.05)")
    b.add_argument("--seed", type=_seed, default=0, metavar="S", help="noise seed (default 0)")
    b.add_argument("--set", action="append", metavar="KEY.PATH=VALUE", help="override a scenario value")
    b.add_argument("--out", default="-", metavar="FILE", help="CSV file (default - : stdout)")
    b.add_argument("-q", "--quiet", action="store_true", help="no notes on stderr")
    b.set_defaults(func=cmd_blocked_force)

    e = esub.add_parser("excitation", help="closed-loop run at several speeds in both directions (t, x, u CSV)")
    e.add_argument("scenario", metavar="FILE|NAME")
    e.add_argument("--speeds", type=_speeds, default=[0.05, 0.1, 0.2, 0.4], metavar="V1,V2,..",
                   help="cruise speeds [m/s] (default 0.05,0.1,0.2,0.4)")
    e.add_argument("--stroke", type=_positive, default=0.2, metavar="S", help="move length [m] (default 0.2)")
    e.add_argument("--accel", type=_positive, default=2.0, metavar="A", help="acceleration [m/s^2] (default 2)")
    e.add_argument("--bandwidth", type=_positive, default=20.0, metavar="HZ",
                   help="PID loop: triple closed-loop pole at -2 pi HZ (default 20)")
    e.add_argument("--seed", type=_seed, metavar="S", help="encoder-noise seed (default: the scenario's)")
    e.add_argument("--set", action="append", metavar="KEY.PATH=VALUE", help="override a scenario value")
    e.add_argument("--out", default="-", metavar="FILE", help="CSV file (default - : stdout)")
    e.add_argument("--npz", metavar="FILE", help="also write the full result (.npz)")
    e.add_argument("-q", "--quiet", action="store_true", help="no notes on stderr (warnings still)")
    e.set_defaults(func=cmd_excitation)

    from ..analysis.operating import DEFAULT_VELOCITY

    f = esub.add_parser("frf", help="the plant's frequency response (input to position) measured in closed loop "
                        "on the simulated stage (CSV for analyze --plant-frf)")
    f.add_argument("scenario", metavar="FILE|NAME")
    f.add_argument("--controller", "-c", metavar="NAME",
                   help="the loop that holds the stage (default: the scenario's first with a linear part)")
    f.add_argument("--velocity", type=_speed, default=DEFAULT_VELOCITY, metavar="V",
                   help=f"constant speed of the measurement [m/s] (default {DEFAULT_VELOCITY:g}: Coulomb friction stays "
                   "one constant force)")
    f.add_argument("--f-lo", type=_positive, default=1.0, metavar="HZ", help="lowest line [Hz] (default 1)")
    f.add_argument("--f-hi", type=_positive, metavar="HZ", help="highest line [Hz] (default a third of Nyquist)")
    f.add_argument("--periods", type=_periods, default=8, metavar="N", help="1 s periods averaged (default 8)")
    f.add_argument("--seed", type=_seed, default=0, metavar="S", help="multisine phases seed (default 0)")
    f.add_argument("--set", action="append", metavar="KEY.PATH=VALUE", help="override a scenario value")
    f.add_argument("--out", default="-", metavar="FILE", help="CSV file (default - : stdout)")
    f.add_argument("-q", "--quiet", action="store_true", help="no notes on stderr")
    f.set_defaults(func=_cmd_frf)


def _cmd_frf(args) -> int:
    from .frf import cmd_experiment_frf

    return cmd_experiment_frf(args)


def _periods(text):
    try:
        n = int(text)
    except ValueError:
        n = 0
    if not 1 <= n <= 1000:
        raise argparse.ArgumentTypeError(f"{text!r} is invalid: accepted is an integer from 1 to 1000")
    return n
