"""``linmotor design``: a controller's parameters computed from the scenario's nominal plant.

::

    linmotor design SCENARIO --controller PID|DCARC1|DCARC2|DCARC1-fast|ARC|DOB|PI-DOB|PADOB
                    [--bandwidth HZ] [--from-estimate motion.json] [--harmonics N] [--pitch P]
                    [--json FILE|-] [--scenario-out NEW.toml] [--name NAME] [--set KEY.PATH=VALUE ...]

Prints the rule's values, every designed parameter and the designed loop's crossover and margins
on the loop model as simulated (:func:`linmotor.design.loop_check`); ``--json`` writes them by
name (``kp``, ``ki``, ``kd``, ...); ``--scenario-out`` writes the scenario with the designed
controller's entry (replacing the entry of that name, or added). See docs/designing.md.
"""

from __future__ import annotations

import math
import re
import sys
from pathlib import Path

from .common import UsageError, check_json_dest, check_outputs_apart, info, number, overrides, scenario_inputs

#: the presets a design exists for (linmotor.design.CONTROLLERS, listed here so that the parser stays light)
CONTROLLERS = ("PID", "DCARC1", "DCARC2", "DCARC1-fast", "ARC", "DOB", "PI-DOB", "PADOB")
#: how the text names a parameter (the rest by their scenario names)
LABELS = {"kp": "Kp", "ki": "Ki", "kd": "Kd"}

_positive = number("a frequency > 0 in Hz", lambda v: v > 0)
_pitch = number("a magnet pitch > 0 in m", lambda v: v > 0)


def _harmonics(text: str) -> int:
    import argparse

    try:
        n = int(text)
    except ValueError:
        n = -1
    if not 0 <= n <= 100:
        raise argparse.ArgumentTypeError(f"{text!r} is invalid: accepted is an integer from 0 to 100")
    return n


def _controller(text: str) -> str:
    import argparse

    if text not in CONTROLLERS:
        raise argparse.ArgumentTypeError(f"{text!r} is invalid: accepted is one of {', '.join(CONTROLLERS)}")
    return text


def register(sub) -> None:
    """Add the ``design`` subcommand to the ``linmotor`` parser's subparsers."""
    sp = sub.add_parser("design", help="compute a controller's parameters from the scenario's nominal plant "
                        "(pole pattern at a bandwidth; docs/designing.md)")
    sp.add_argument("scenario", metavar="FILE|NAME")
    sp.add_argument("--controller", "-c", required=True, type=_controller, metavar="PRESET",
                    help="the preset to design: " + ", ".join(CONTROLLERS))
    sp.add_argument("--bandwidth", type=_positive, metavar="HZ",
                    help="the loop's gain crossover [Hz] (default: the reference design, the paper's pattern)")
    sp.add_argument("--from-estimate", metavar="FILE.json",
                    help="the nominal plant from `linmotor identify motion --json` (M, B, A_f, cogging)")
    sp.add_argument("--harmonics", type=_harmonics, metavar="N",
                    help="cogging harmonics of ARC/DCARC (default 3 with a cogging term, else 0)")
    sp.add_argument("--pitch", type=_pitch, metavar="P", help="magnet pitch [m] (default: the plant's cogging term)")
    sp.add_argument("--set", action="append", metavar="KEY.PATH=VALUE", help="override a scenario value (repeatable)")
    sp.add_argument("--json", metavar="FILE", help="write the design as JSON (- for stdout)")
    sp.add_argument("--scenario-out", metavar="NEW.toml",
                    help="write the scenario with the designed controller's entry")
    sp.add_argument("--name", metavar="NAME", help="the entry's name in --scenario-out (default: the preset's)")
    sp.add_argument("-q", "--quiet", action="store_true", help="no notes on stderr")
    sp.set_defaults(func=cmd_design)


def _check_file_dest(opt: str, dest: str | None) -> None:
    if dest is None:
        return
    from ..files import check_writable_file

    if dest in ("", "-"):
        raise UsageError(f"{opt} {dest!r} is invalid: accepted is a file path")
    try:
        check_writable_file(Path(dest), opt)
    except ValueError as exc:
        raise UsageError(str(exc).replace(" or - (standard output)", "")) from None


def _estimate(path: str):
    import json

    from ..design.nominal import from_estimate
    from ..files import read_text

    try:
        text = read_text(path, "the JSON file of linmotor identify motion --json")
    except ValueError as exc:
        raise UsageError(f"--from-estimate {exc}") from None
    try:
        rec = json.loads(text)
    except json.JSONDecodeError as exc:
        raise UsageError(f"--from-estimate {path}: line {exc.lineno}: {exc.msg}: accepted is the JSON of "
                         "linmotor identify motion --json") from None
    try:
        return from_estimate(rec, where=f"--from-estimate {path}")
    except ValueError as exc:
        raise UsageError(str(exc)) from None


def _units(design) -> dict:
    """parameter -> its unit in the design's input unit (the field specs' V replaced)."""
    from .. import components as C
    from ..control import registry

    cls = registry.presets()[design.controller].cls
    u = design.nominal.unit
    return {f.name: re.sub(r"\bV\b", u, s.unit or "") for f, s in C.field_specs(cls)}


def _fmt(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return f"{v:.6g}"
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_fmt(x) for x in v) + "]"
    return str(v)


def _poles(pattern: dict) -> str:
    out = []
    for re_, im in pattern["closed_loop_poles"]:
        if im < -1e-9:
            continue
        out.append(f"{re_:.4g} ± {im:.4g}j" if im > 1e-9 else f"{re_:.4g}")
    return ", ".join(out)


def _rule(d) -> str:
    u = d.nominal.unit
    p = d.pattern
    w = d.rate
    if d.structure in ("pid", "arc"):
        return (f"k1 = 0.6 w = {p['k1']:.6g} 1/s, ks = M w = {p['ks']:.6g} {u}/(m/s), gamma5 = 0.04 M w^2 = "
                f"{p['gamma5']:.6g} {u}/m (PID equivalent, eq (41): Kp = {p['kp']:.6g}, Ki = {p['ki']:.6g}, "
                f"Kd = {p['kd']:.6g}); closed-loop poles {_poles(p)} rad/s")
    return (f"K0 = Mn w = {p['K0']:.6g} {u}/(m/s), lambda = 0.3 w = {p['lam']:.6g} 1/s, Q binomial order 3 at "
            f"w/2 = {p['q_bandwidth']:.6g} Hz; error poles -K0/Mn = {-p['K0'] / d.nominal.M:.4g}, -lambda = "
            f"{-p['lam']:.4g} rad/s (w = {w:.6g})")


#: what the reference design (no --bandwidth) is
REFERENCE = {"pid": "the DCARC paper's k1 = 300, ks = 500 x 0.1, gamma5 = 1000 at M = 0.1",
             "arc": "the DCARC paper's k1 = 300, ks = 500 x 0.1, gamma5 = 1000 at M = 0.1",
             "dob": "the DOB presets' K0/Mn = 200 rad/s", "pi-dob": "the DOB presets' K0/Mn = 200 rad/s"}


def _text(s, d, loop, reference: bool) -> str:
    nom = d.nominal
    u = nom.unit
    ref = f" (no --bandwidth: the reference design, {REFERENCE[d.structure]})" if reference else ""
    lines = [f"{s.name}: {d.controller} designed for a crossover of {d.bandwidth_hz:.4g} Hz, pattern rate "
             f"w = {d.rate:.6g} rad/s{ref}",
             f"  nominal plant ({nom.source}): M = {nom.M:.6g} {u}/(m/s^2), B = {nom.B:.6g} {u}/(m/s), "
             f"Af = {nom.Af:.6g} {u}" + (f", kf = {nom.kf:g} N/{u}" if u != "N" else "")
             + (f", cogging pitch {nom.pitch:g} m, largest amplitude {nom.cogging:.4g} {u}" if nom.pitch else "")
             + (f", u_max = {nom.u_max:g} {u}" if math.isfinite(nom.u_max) else ""),
             f"  rule: {_rule(d)}"]
    units = _units(d)
    for k, v in d.params.items():
        label = LABELS.get(k, k)
        unit = units.get(k, "")
        lines.append(f"  {label} = {_fmt(v)}" + (f" {unit}" if unit and not isinstance(v, str) else "")
                     + (f"   ({k})" if label != k else ""))
    if loop is not None:
        cx = loop["crossover_hz"]
        pm = loop["phase_margin_deg"]
        gm = loop["gain_margin_db"]
        mm = loop["modulus_margin"]
        lines.append(
            f"  loop model as simulated ({loop['model_of']}, Ts {s.options.Ts:g} s, delay {s.options.delay}, at "
            f"{loop['operating_velocity']:g} m/s): "
            + ("crossover -" if cx is None else f"crossover {cx:.4g} Hz ({100 * loop['crossover_error']:+.1f} % of "
               f"{d.bandwidth_hz:.4g})")
            + ("" if pm is None else f", phase margin {pm:.1f} deg")
            + ("" if gm is None else f", gain margin {gm:.1f} dB")
            + ("" if mm is None else f", modulus margin {mm:.3f}")
            + (", stable" if loop["closed_loop_stable"] else ", UNSTABLE"))
    return "\n".join(lines)


def _scenario_text(s, d, entry: str, source_desc: str, dest: str) -> str:
    """The resolved scenario with the designed entry (replacing the entry of that name, or added)."""
    import tomllib

    import tomli_w

    from .. import scenarios

    data = tomllib.loads(scenarios.to_toml(s.config))
    ctrls = data.setdefault("controllers", [])
    new = {"name": entry, "preset": d.controller, "params": dict(d.params)}
    for i, c in enumerate(ctrls):
        if c.get("name") == entry:
            ctrls[i] = new
            break
    else:
        ctrls.append(new)
    head = (f"# Scenario {s.name!r} with controller {entry!r} ({d.controller}) designed by `linmotor design` for a\n"
            f"# crossover of {d.bandwidth_hz:.6g} Hz from {source_desc}; the rules: docs/designing.md.\n"
            "# Check it with `linmotor validate FILE`, run it with `linmotor run FILE`.\n")
    return head + tomli_w.dumps(data)


def _check_loads(text: str, dest: str) -> None:
    """The written scenario loads exactly as `linmotor run` would (checked beside the destination,
    so that its relative file paths resolve)."""
    import os
    import tempfile

    parent = Path(dest).resolve().parent
    if not (parent.is_dir() and os.access(parent, os.W_OK)) or (Path(dest).exists() and not Path(dest).is_file()):
        with tempfile.TemporaryDirectory() as d:   # a new directory, or a device: checked elsewhere
            return _check_in(text, dest, Path(d))
    return _check_in(text, dest, parent)


def _check_in(text: str, dest: str, parent: Path) -> None:
    import os
    import tempfile

    from .. import scenarios

    fd, tmp = tempfile.mkstemp(prefix=".design.", suffix=".toml", dir=parent)
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text)
        try:
            scenarios.load(tmp)
        except scenarios.ScenarioError as exc:
            raise UsageError(f"--scenario-out {dest}: the design is not a valid scenario: "
                             f"{str(exc).split(': ', 1)[-1]}") from None
    finally:
        Path(tmp).unlink(missing_ok=True)


def cmd_design(args) -> int:
    from .. import scenarios
    from ..design import laws
    from ..design.check import loop_check
    from ..design.nominal import from_stage, with_estimate
    from ..files import atomic_write, write_json

    check_json_dest(args.json)
    _check_file_dest("--scenario-out", args.scenario_out)
    if args.name is not None and not args.scenario_out:
        raise UsageError("--name is invalid without --scenario-out: accepted is --name with --scenario-out FILE")
    if args.name is not None and not args.name.strip():
        raise UsageError("--name '' is invalid: accepted is a controller name")
    adaptive = args.controller in ("DCARC1", "DCARC2", "DCARC1-fast", "ARC")
    for opt in ("harmonics", "pitch"):
        if getattr(args, opt) is not None and not adaptive:
            raise UsageError(f"--{opt} is invalid for {args.controller}: accepted only for DCARC1, DCARC2, "
                             "DCARC1-fast and ARC")
    if args.from_estimate == "":
        raise UsageError("--from-estimate '': is an empty path; accepted is the JSON file of linmotor identify "
                         "motion --json")
    est = _estimate(args.from_estimate) if args.from_estimate is not None else None
    s = scenarios.load(args.scenario, overrides(args.set), controllers=())
    check_outputs_apart([("--json", args.json), ("--scenario-out", args.scenario_out)],
                        [*scenario_inputs(args.scenario, s), ("estimate", args.from_estimate)])
    nom = from_stage(s.stage, s.options, source=f"the plant of scenario {s.name!r}")
    if est is not None:
        nom = with_estimate(nom, est)
    kw = {"harmonics": args.harmonics, "pitch": args.pitch} if adaptive else {}
    try:
        d = laws.design(args.controller, nom, args.bandwidth, **kw)
    except ValueError as exc:
        raise UsageError(f"{s.name}: {args.controller}: {exc}") from None
    try:
        loop = loop_check(d, s.stage, s.options)
    except ValueError as exc:
        raise UsageError(f"{s.name}: the loop model of the designed {args.controller}: {exc}") from None
    text_out = None
    entry = args.name or d.controller
    if args.scenario_out:
        src = f"the estimate {args.from_estimate}" if est is not None else "the scenario's plant"
        text_out = _scenario_text(s, d, entry, src, args.scenario_out)
        _check_loads(text_out, args.scenario_out)
    notes = list(d.notes)
    if loop["crossover_error"] is not None and abs(loop["crossover_error"]) > 0.1:
        notes.append(f"the designed loop crosses over at {loop['crossover_hz']:.4g} Hz, "
                     f"{100 * loop['crossover_error']:+.0f} % from the requested {d.bandwidth_hz:.4g} Hz: the rule "
                     "leaves out the sampling, the delay and the viscous term, which matter at this bandwidth")
    if loop["phase_margin_deg"] is not None and loop["phase_margin_deg"] < 30:
        notes.append(f"the designed loop's phase margin is {loop['phase_margin_deg']:.1f} deg (< 30): lower "
                     "--bandwidth")
    if not loop["closed_loop_stable"]:
        notes.append("the designed loop is UNSTABLE on the loop model: lower --bandwidth")
    print(_text(s, d, loop, args.bandwidth is None), file=sys.stderr if args.json == "-" else sys.stdout)
    for n in notes:
        print(f"linmotor: warning: {' '.join(n.split())}", file=sys.stderr)
    if args.json:
        rec = {"scenario": s.name, **d.to_json(), "loop": loop, "warnings": notes}
        rec.pop("notes", None)
        write_json(rec, args.json)
    if text_out is not None:
        with atomic_write(args.scenario_out) as f:
            f.write(text_out)
        info(f"wrote {args.scenario_out} (controller {entry!r}; run it: linmotor run {args.scenario_out} -c {entry})",
             args.quiet)
    return 0
