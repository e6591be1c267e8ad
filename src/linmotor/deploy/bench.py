"""The cost of an exported step: time per call on this machine, instruction count, object size.

:func:`bench` compiles the module with :data:`linmotor.codegen.build.CFLAGS` and a small driver
(:file:`codegen/c/bench.c`) that calls the step on the inputs of a short simulated run of the
scenario, cycled: the median time per call over batches of 100 calls (>= 1e5 calls), the
instructions per call counted by valgrind's callgrind when valgrind is installed (repeatable on a
loaded machine), the sizes of the object's sections (``size -A``) and of the structs. With
``arm-none-eabi-gcc`` on the path the module is also compiled for a Cortex-M4F and an M7 and its
sizes reported; without it that entry says why it is missing.
"""

from __future__ import annotations

import shutil
import subprocess
import tempfile
from importlib import resources
from pathlib import Path

import numpy as np

from ..codegen.build import CFLAGS, compile_check, compiler
from .export import module_of

__all__ = ["ARM_TARGETS", "bench"]

#: the cross-compilation targets (-mcpu, -mfpu) with the hard-float ABI
ARM_TARGETS = {"cortex-m4f": ("cortex-m4", "fpv4-sp-d16"), "cortex-m7": ("cortex-m7", "fpv5-d16")}


def _sizes(obj: Path, size_tool: str = "size") -> dict:
    """Bytes of code (.text), constants (.rodata), initialized and zeroed data of an object file."""
    tool = shutil.which(size_tool)
    if tool is None:
        return {}
    r = subprocess.run([tool, "-A", str(obj)], capture_output=True, text=True, check=True)
    out = {"text": 0, "rodata": 0, "data": 0, "bss": 0}
    for line in r.stdout.splitlines():
        parts = line.split()
        if len(parts) >= 2 and parts[1].isdigit():
            sec = parts[0]
            for key in out:
                if sec == f".{key}" or sec.startswith(f".{key}."):
                    out[key] += int(parts[1])
    return out


def _inputs(scenario, controller: str, seconds: float) -> np.ndarray:
    res = scenario.run(controller, seconds)
    return np.ascontiguousarray(np.column_stack((res.y, res.v_meas, res.ref, np.concatenate(([0.0], res.u[:-1])))))


def bench(scenario, controller: str, precision: str = "float64", calls: int = 100_000, seconds: float = 0.2,
          callgrind_calls: int | None = None) -> dict:
    """The cost of ``controller``'s exported step (see the module's text); a dict of
    ``ns_per_step``, ``calls``, ``instructions_per_step`` (None without valgrind), ``object`` sizes
    [bytes], ``params_bytes``, ``state_bytes`` and ``arm`` ({target: sizes} or the reason it is
    missing)."""
    cc = compiler()
    m = module_of(scenario, controller, precision)
    inputs = _inputs(scenario, controller, seconds)
    Ts = float(scenario.options.Ts)
    item = 4 if precision == "float32" else 8
    out = {"controller": controller, "precision": precision, "params_bytes": item * m.n_params,
           "state_bytes": item * (m.n_state + m.n_signals)}
    with tempfile.TemporaryDirectory() as tmp:
        d = Path(tmp)
        for name, text in m.files.items():
            (d / name).write_text(text, encoding="utf-8")
        obj = compile_check(m, d, CFLAGS, cc)
        out["object"] = _sizes(obj)
        driver = resources.files("linmotor.codegen").joinpath("c", "bench.c").read_text(encoding="utf-8")
        (d / "bench.c").write_text(driver.replace("@N@", m.name), encoding="utf-8")
        exe = d / "bench"
        subprocess.run([cc, "-std=c99", "-O2", "-ffp-contract=off", "-o", str(exe), str(d / "bench.c"), str(obj),
                        "-lm"], check=True, capture_output=True, text=True)
        (d / "inputs.bin").write_bytes(inputs.tobytes())
        args = [str(d / "inputs.bin"), str(inputs.shape[0])]
        r = subprocess.run([str(exe), *args, str(int(calls)), "time", repr(Ts)], capture_output=True, text=True,
                           check=True)
        ns, n = r.stdout.split()
        out["ns_per_step"], out["calls"] = float(ns), int(n)
        out["instructions_per_step"] = None
        vg = shutil.which("valgrind")
        if vg is not None:
            cg = d / "callgrind.out"
            ncg = int(calls if callgrind_calls is None else callgrind_calls)
            subprocess.run([vg, "--tool=callgrind", f"--callgrind-out-file={cg}", f"--toggle-collect={m.name}_step",
                            str(exe), *args, str(ncg), "count", repr(Ts)],
                           capture_output=True, text=True, check=True)
            total = None
            for line in cg.read_text().splitlines():
                if line.startswith(("summary:", "totals:")):
                    total = int(line.split()[1])
            if total is not None:
                out["instructions_per_step"] = total / (ncg // 100 * 100)
        out["arm"] = _arm(m, d)
    return out


def _arm(m, d: Path):
    gcc = shutil.which("arm-none-eabi-gcc")
    if gcc is None:
        return "skipped: arm-none-eabi-gcc not found (Debian: apt-get install gcc-arm-none-eabi)"
    sizes = {}
    for target, (cpu, fpu) in ARM_TARGETS.items():
        obj = d / f"{m.name}-{target}.o"
        subprocess.run([gcc, *CFLAGS, "-mthumb", f"-mcpu={cpu}", f"-mfpu={fpu}", "-mfloat-abi=hard", "-c",
                        str(d / f"{m.name}.c"), "-o", str(obj)], check=True, capture_output=True, text=True)
        sizes[target] = _sizes(obj, "arm-none-eabi-size")
    return sizes


