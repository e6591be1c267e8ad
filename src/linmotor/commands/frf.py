"""A measured plant FRF: ``linmotor experiment frf`` (measure one on the simulated stage) and
``linmotor analyze --plant-frf`` (the scenario's controllers around it). See docs/analysis.md."""

from __future__ import annotations

import sys

from .common import UsageError, check_json_dest, info, overrides

#: the table's extra columns of ``analyze --plant-frf`` (also in the JSON records)
FRF_COLUMNS = ("frf_vs_model_max_abs_db", "frf_vs_model_max_abs_deg")


def _linear_controller(s, name: str | None):
    """The named controller, or the scenario's first with a linear part (the loop that holds the stage)."""
    from ..analysis import NoLinearPart
    from ..analysis.model import controller_blocks

    if name is not None:
        c = s.controller(name)  # ScenarioError naming the accepted controllers
        try:
            controller_blocks(c, s.options.Ts)
        except NoLinearPart as exc:
            raise UsageError(f"--controller {name}: {' '.join(str(exc).split())}") from None
        return c
    for c in s.controllers:
        try:
            controller_blocks(c, s.options.Ts)
            return c
        except NoLinearPart:
            continue
    raise UsageError(f"scenario {s.name!r}: none of its controllers has a linear part to hold the stage during the "
                      "measurement; accepted are PID-FF, DOB/PI-DOB, ARC and DCARC (name one with -c)")


def cmd_experiment_frf(args) -> int:
    """``linmotor experiment frf SCENARIO --out FRF.csv``."""
    from .. import scenarios
    from ..analysis.frf import write_csv
    from ..analysis.measure import measure_frf
    from ..errors import RunFailed
    from ..report.records import input_unit
    from ..sim.engine import SimulationDiverged

    check_json_dest(args.out)
    s = scenarios.load(args.scenario, overrides(args.set))
    c = _linear_controller(s, args.controller)
    try:
        m = measure_frf(s.stage, c, s.options, velocity=args.velocity, f_lo=args.f_lo, f_hi=args.f_hi,
                        periods=args.periods, seed=args.seed)
    except SimulationDiverged as exc:
        raise RunFailed(f"experiment frf {s.name}: {exc}") from None
    except ValueError as exc:
        raise UsageError(f"experiment frf: {exc}") from None
    p = m.plant
    unit = input_unit(s.stage.plant.motor.kf)
    write_csv(p, args.out, header=(
        f"plant FRF of {s.name}: measured position [m] per applied input [{unit}] (magnitude linear, phase in "
        f"degrees), measured in closed loop under {c.name} at {m.velocity:.9g} m/s with a multisine of "
        f"{m.amplitude:.4g} {unit} peak ({p.f_hz.size} lines, {args.periods} periods averaged)\n"
        "coherence: of the multisine and the measured position, per line"))
    if args.out != "-" and not args.quiet:
        print(f"wrote {args.out}: {p.f_hz.size} lines, {p.f_hz[0]:g} .. {p.f_hz[-1]:g} Hz, coherence "
              f"{p.coherence.min():.4f} .. {p.coherence.max():.4f} (under {c.name} at {m.velocity:.4g} m/s)",
              file=sys.stderr)
    return 0


def read_plant_frf(path: str, Ts: float):
    from ..analysis.frf import read_csv

    try:
        return read_csv(path, Ts)
    except ValueError as exc:
        raise UsageError(f"--plant-frf {exc}") from None


def analyze_plant_frf(s, c, plant, velocity: float, path: str) -> tuple[dict, object]:
    """(record, loop) of controller ``c`` of scenario ``s`` around the measured ``plant``."""
    from ..analysis.frf import frf_loop, frf_margins, model_agreement

    loop = frf_loop(s.stage, c, s.options, plant, velocity=velocity)
    rec = {"scenario": s.name, "controller": c.name, **frf_margins(loop), **model_agreement(loop),
           "plant_frf": str(path), "operating_velocity": velocity, "Ts": s.options.Ts, "delay": s.options.delay,
           "model": {k: v for k, v in loop.info.items()}}
    return rec, loop


def write_plant_frf_outputs(d, s, items, quiet: bool) -> None:
    """Bode and Nyquist figures and the per-line CSV of each (controller, loop, record) in ``d``."""
    import numpy as np

    from ..analysis.figures import frf_bode_figure, frf_nyquist_figure
    from ..files import file_stem, write_csv
    from ..report.figures import save

    for c, loop, rec in items:
        stem = f"{s.name}_{c.name}"
        save(frf_bode_figure(loop, rec, f"{s.name}: {c.name} around the measured plant"), d, f"{stem}_frf_bode")
        save(frf_nyquist_figure(loop, rec, f"{s.name}: {c.name} around the measured plant"), d,
             f"{stem}_frf_nyquist")
        Lm = loop.model.response(loop.model.L, loop.f_hz)
        coh = loop.plant.coherence if loop.plant.coherence is not None else np.full(loop.f_hz.size, np.nan)
        rows = [{"f_hz": float(f), "P_db": float(20 * np.log10(abs(p))), "P_deg": float(np.degrees(np.angle(p))),
                 "L_db": float(20 * np.log10(abs(a))), "L_deg": float(np.degrees(np.angle(a))),
                 "L_model_db": float(20 * np.log10(abs(b))), "L_model_deg": float(np.degrees(np.angle(b))),
                 "S_db": float(-20 * np.log10(abs(1 + a))), "coherence": float(co)}
                for f, p, a, b, co in zip(loop.f_hz, loop.plant.values, loop.L, Lm, coh)]
        write_csv(rows, d / f"{file_stem(s.name, c.name)}_plant_frf.csv")
    info(f"wrote {d}/: <scenario>_<controller>_frf_bode.png/.svg, _frf_nyquist.png/.svg, _plant_frf.csv, "
         "analysis.json", quiet)
