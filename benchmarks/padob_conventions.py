"""PADOB's two conventions, measured: the velocity error (raw / half-sample) and the switch
condition (travel / samples), on both cases of the PADOB paper (docs/padob.md).

Prints, for PADOB and PADOB-paper, the maximum |e| in period 10 and the RMS of e over the
last period (true error, µm) for each combination. Run: .venv/bin/python benchmarks/padob_conventions.py
"""

from __future__ import annotations

import itertools

from linmotor import scenarios


def main() -> None:
    print("case   controller   velocity     switch    period-10 max |e| [um]  last-period RMS [um]")
    for case, ctrl in itertools.product(("padob-case1", "padob-case2"), ("PADOB", "PADOB-paper")):
        for velocity, switch in itertools.product(("half_sample", "raw"), ("travel", "samples")):
            s = scenarios.load(case, {f"controllers[{ctrl}].params.velocity": velocity,
                                      f"controllers[{ctrl}].params.switch": switch})
            m = s.run(ctrl).metrics()
            print(f"{case[-5:]}  {ctrl:<11}  {velocity:<11}  {switch:<8}  "
                  f"{m['e_max_per_period_um'][9]:22.3f}  {m['e_rms_per_period_um'][-1]:20.3f}")


if __name__ == "__main__":
    main()
