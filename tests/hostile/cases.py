"""Hostile-input cases of the ``linmotor`` command, written from its documentation (README.md,
docs/*.md, ``--help``): what a careless or malicious user may type, and what the documented
promises say must happen.

Each case is a ``Case``: the command line (``{NAME}`` fields are the fixture files of the case's
directory, listed in ``FIXTURES``; the command runs in that directory), the files it sets up, the
exit codes the documentation promises, the words the error line must name, and how it is run
(closed stdout, ``| head -1``, a signal, two at once). ``run_cases.py`` executes them.

Expectations: ``"error"`` is bad input (exit 2, one line naming the thing), ``"ok"`` a success
(exit 0), ``"fail"`` a failed run or environment (exit 1, one line), ``"int"`` / ``"term"`` an
interrupted command (130 / 143); ``"ok|error"`` means either is a kept promise (accepted and
meaningful, or refused in one line).
"""

from __future__ import annotations

from dataclasses import dataclass, field

# Files every case directory starts with (made once by run_cases.py with linmotor itself).
FIXTURES = {
    "S": "s.toml",            # linmotor show demo --set duration=0.1
    "BASE": "base.toml",      # a [plant]-only base ...
    "CHILD": "child.toml",    # ... extended by a whole scenario
    "LOG": "run.csv",         # experiment excitation demo (t, x, u)
    "MAP": "map.csv",         # experiment blocked-force demo (position, force)
    "FRF": "frf.csv",         # experiment frf demo
    "NPZ": "res.npz",         # a run's result
    "EST": "est.json",        # identify motion --json of run.csv
    "SW": "sw.toml",          # a 2-case sweep of s.toml
}

SHORT = "--duration 0.05 -q"
TUNE = "tune {S} -c PID --params kp,kd --trials 2 --duration 0.05 -q"
SWEEP = "sweep {SW} -j 1 -q"


@dataclass(frozen=True)
class Case:
    name: str
    cmd: str
    expect: str = "error"
    names: tuple = ()            # the error line names one of these (case-insensitive)
    setup: tuple = ()            # ("write", path, text|bytes), ("mkdir", path), ("fifo", path),
                                 # ("symlink", target, path), ("chmod", path, mode),
                                 # ("derive", fixture, path, transform), ("huge", path, bytes)
    may_write: tuple = ()        # files of the directory this case may replace
    mode: str = "plain"          # plain | closed-stdout | closed-stderr | head1 | sigint:T |
                                 # sigterm:T | twice (two at once)
    stdin: bytes | None = None
    check: str = ""              # a name in run_cases.CHECKS: extra meaning check on success
    timeout: float = 120.0
    script: bool = False         # run the installed console script instead of python -m linmotor
    tags: tuple = field(default_factory=tuple)


def C(name, cmd, expect="error", *names, **kw):
    return Case(name, cmd, expect, tuple(names), **kw)


BAD_NUMBERS = {
    "nan": "nan", "inf": "inf", "neg-inf": "-inf", "huge": "1e308", "overflow": "1e309",
    "neg-zero": "-0", "denormal": "1e-320", "hex": "0x10", "word": "ten", "empty": "''",
}

CASES: list[Case] = []
add = CASES.append

# ---- the root and list ----------------------------------------------------------------------
add(C("root-no-command", "", "error", "command"))
add(C("root-unknown-command", "runn demo", "error", "runn"))
add(C("root-version", "--version", "ok"))
add(C("list-extra-arg", "list demo", "error", "demo"))
add(C("list-head1", "list", "ok", mode="head1"))
add(C("list-closed-stdout", "list", "ok|fail", mode="closed-stdout"))
add(C("list-closed-stderr", "list", "ok", mode="closed-stderr"))
add(C("help-head1", "run --help", "ok", mode="head1"))
add(C("sigint-while-importing", "run demo -q", "int", mode="sigint:0.3"))
add(C("sigterm-while-importing", "run demo -q", "term", mode="sigterm:0.3"))
add(C("script-sigint-while-importing", "run demo -q", "int", mode="sigint:0.5", script=True))
add(C("script-sigterm-while-importing", "run demo -q", "term", mode="sigterm:0.5", script=True))
add(C("script-sigint-later", "run demo -q", "int", mode="sigint:2.5", script=True))
add(C("script-bad-option", "run demo --durationn 1", "error", "--durationn", script=True))

# ---- show -------------------------------------------------------------------------------------
add(C("show-missing-file", "show nothere.toml", "error", "nothere.toml"))
add(C("show-unknown-builtin", "show demoo", "error", "demoo"))
add(C("show-directory", "show d.toml", "error", "d.toml", setup=(("mkdir", "d.toml"),)))
add(C("show-empty-file", "show e.toml", "error", "e.toml", setup=(("write", "e.toml", ""),)))
add(C("show-binary-file", "show b.toml", "error", "b.toml",
      setup=(("write", "b.toml", bytes(range(256)) * 8),)))
add(C("show-utf16-file", "show u.toml", "error|ok", "u.toml", setup=(("derive", "S", "u.toml", "utf16"),)))
add(C("show-bom-file", "show u.toml", "ok|error", "u.toml", setup=(("derive", "S", "u.toml", "bom"),)))
add(C("show-crlf-file", "show u.toml", "ok", setup=(("derive", "S", "u.toml", "crlf"),)))
add(C("show-symlink-loop", "show loop.toml", "error", "loop.toml",
      setup=(("symlink", "loop.toml", "loop.toml"),)))
add(C("show-fifo-input", "show f.toml", "error", "f.toml", setup=(("fifo", "f.toml"),)))
add(C("show-unreadable", "show r.toml", "error", "r.toml",
      setup=(("derive", "S", "r.toml", "copy"), ("chmod", "r.toml", 0o000)), tags=("root-skips",)))
add(C("show-long-name", "show " + "a" * 300 + ".toml", "error", "aaaa"))
add(C("show-set-nan", "show {S} --set duration=nan", "error", "duration"))
add(C("show-set-unknown-path", "show {S} --set sim.Tss=1", "error", "sim.Tss"))
add(C("show-set-no-equals", "show {S} --set duration", "error", "duration"))
add(C("show-set-bad-toml", "show {S} --set 'duration=[1,'", "error", "duration"))
add(C("show-head1", "show dcarc-case1-set1", "ok", mode="head1"))
add(C("show-closed-stdout", "show demo", "fail", mode="closed-stdout"))
add(C("show-dev-full", "show demo", "fail", mode="stdout-devfull"))
add(C("show-huge-file", "show h.toml", "error", "h.toml", setup=(("huge", "h.toml", 60_000_000),), timeout=60))
add(C("show-extends-self", "show self.toml", "error", "self.toml",
      setup=(("write", "self.toml", 'extends = "self.toml"\nname = "x"\nduration = 1.0\n'),)))
add(C("show-extends-cycle", "show a.toml", "error", "a.toml", "b.toml",
      setup=(("write", "a.toml", 'extends = "b.toml"\nname = "a"\n'),
             ("write", "b.toml", 'extends = "a.toml"\nname = "b"\n'))))
add(C("show-extends-missing", "show a.toml", "error", "gone.toml",
      setup=(("write", "a.toml", 'extends = "gone.toml"\nname = "a"\nduration = 1.0\n'),)))
add(C("show-extends-directory", "show a.toml", "error", "dir.toml",
      setup=(("mkdir", "dir.toml"), ("write", "a.toml", 'extends = "dir.toml"\nname = "a"\nduration = 1.0\n'))))
add(C("show-extends-number", "show a.toml", "error", "extends",
      setup=(("write", "a.toml", 'extends = 5\nname = "a"\nduration = 1.0\n'),)))
add(C("show-extends-long-name", "show a.toml", "error", "extends", "a.toml",
      setup=(("write", "a.toml", 'extends = "' + "x" * 5000 + '"\nname = "a"\nduration = 1.0\n'),)))
add(C("show-extends-chain-9", "show c0.toml", "error", "chain", "extends",
      setup=tuple(("write", f"c{i}.toml", f'extends = "c{i + 1}.toml"\nname = "c{i}"\n') for i in range(9))
      + (("derive", "S", "c9.toml", "copy"),)))
add(C("show-child-ok", "show {CHILD}", "ok"))

# ---- validate ---------------------------------------------------------------------------------
for key, val in [("duration", "nan"), ("duration", "inf"), ("duration", "-0.0"), ("duration", "1e-320"),
                 ("duration", "1e308"), ("sim.Ts", "1e-308"), ("sim.Ts", "0x10"), ("sim.substeps", "0"),
                 ("sim.substeps", "1e9"), ("sim.substeps", "true"), ("sim.delay", "-1"),
                 ("plant.motor.mass", "-0.0"), ("plant.motor.mass", "1e308"), ("plant.motor.kf", "0"),
                 ("plant.motor.payload", "-1"), ("encoder.resolution", "1e308"),
                 ("encoder.noise_std", "1e308"), ("encoder.seed", "-1"), ("encoder.seed", "1e30"),
                 ("actuator.u_max", "0"), ("actuator.u_max", "nan"), ("plant.external.frequency", "1e308"),
                 ("plant.forces[0].pitch", "1e-300"), ("plant.forces[0].amplitudes", "[]"),
                 ("plant.forces[0].amplitudes", "[1e308,1e308,1e308,1e308,1e308]"),
                 ("controllers[PID].params.kp", "inf"), ("controllers[PID].params.kp", "'big'"),
                 ("controllers[PID].params.nosuch", "1"), ("plant.units", "'kN'"), ("controllers[9].params.kp", "1"),
                 ("plant.forces[7].fc", "1"), ("encoder.velocity_cutoff", "1e9")]:
    leaf = key.split(".")[-1].split("[")[0]
    add(C(f"validate-set-{key}-{val}".replace("'", ""), f"validate {{S}} --set {key}={val}", "error", leaf, key))
add(C("validate-ideal-encoder", "validate {S} --set encoder.resolution=0", "ok"))
add(C("validate-stdin-ok", "validate -", "ok", stdin=b"extends = \"demo\"\nduration = 0.5\n"))
add(C("validate-stdin-empty", "validate -", "error", "name", "-", "stdin", "standard input", stdin=b""))
add(C("validate-stdin-binary", "validate -", "error", "-", "stdin", "standard input", stdin=bytes(range(256))))
add(C("validate-stdin-utf16", "validate -", "error|ok", "-", "stdin", "standard input",
      stdin="name = \"x\"\nduration = 1.0\n".encode("utf-16")))
add(C("validate-nul-in-file", "validate z.toml", "error", "z.toml",
      setup=(("write", "z.toml", b'name = "a\x00b"\nextends = "demo"\n'),)))
add(C("validate-unknown-keys-many", "validate k.toml", "error", "k.toml", "unknown",
      setup=(("write", "k.toml", 'extends = "demo"\n' + "".join(f"k{i} = {i}\n" for i in range(100_000))),),
      timeout=30))
add(C("validate-deep-nesting", "validate deep.toml", "error", "deep.toml",
      setup=(("write", "deep.toml", 'extends = "demo"\nx = ' + "[" * 5000 + "]" * 5000 + "\n"),), timeout=30))
add(C("validate-bool-duration", "validate b.toml", "error", "duration",
      setup=(("write", "b.toml", 'extends = "demo"\nduration = true\n'),)))
add(C("validate-string-Ts", "validate b.toml", "error", "Ts",
      setup=(("write", "b.toml", 'extends = "demo"\n[sim]\nTs = "1e-4"\n'),)))
add(C("validate-reference-unknown-type", "validate b.toml", "error", "type", "spiral",
      setup=(("write", "b.toml", 'extends = "demo"\n[reference]\ntype = "spiral"\n'),)))
add(C("validate-no-controllers", "validate b.toml", "error", "controllers",
      setup=(("write", "b.toml", 'extends = "demo"\ncontrollers = []\n'),)))
add(C("validate-duplicate-controller", "validate b.toml", "error", "PID",
      setup=(("write", "b.toml", 'extends = "demo"\n[[controllers]]\nname = "PID"\n[[controllers]]\nname = "PID"\n'),)))
add(C("validate-unknown-preset", "validate b.toml", "error", "preset", "NOPE",
      setup=(("write", "b.toml", 'extends = "demo"\n[[controllers]]\nname = "X"\npreset = "NOPE"\n'),)))
add(C("validate-p2p-tiny-amax", "validate b.toml", "error", "a_max",
      setup=(("write", "b.toml", 'extends = "demo"\n[reference]\ntype = "point_to_point"\ndistance = 0.1\n'
              'v_max = 0.5\na_max = 1e-300\nj_max = 100.0\n'),)))
add(C("validate-window-outside-run", "validate b.toml", "error", "window",
      setup=(("write", "b.toml", 'extends = "demo"\n[[windows]]\nname = "late"\nstart = 50.0\nend = 60.0\n'),)))
add(C("validate-plugin-missing", "validate b.toml", "error", "nosuchplugin",
      setup=(("write", "b.toml", 'extends = "demo"\nplugins = ["nosuchplugin"]\n'),)))
add(C("validate-plugin-raises", "validate b.toml", "error", "badplug",
      setup=(("write", "badplug.py", "raise RuntimeError('boom at import')\n"),
             ("write", "b.toml", 'extends = "demo"\nplugins = ["badplug"]\n'))))
add(C("validate-plugin-syntax-error", "validate b.toml", "error", "synplug",
      setup=(("write", "synplug.py", "def (:\n"),
             ("write", "b.toml", 'extends = "demo"\nplugins = ["synplug"]\n'))))
add(C("validate-plugin-shadow-json", "validate b.toml", "error", "json",
      setup=(("write", "json.py", "x = 1\n"), ("write", "b.toml", 'extends = "demo"\nplugins = ["json"]\n'))))
add(C("validate-plugin-exits", "validate b.toml", "error", "exitplug",
      setup=(("write", "exitplug.py", "import sys\nsys.exit(0)\n"),
             ("write", "b.toml", 'extends = "demo"\nplugins = ["exitplug"]\n'))))
add(C("validate-plugin-path-traversal", "validate b.toml", "error", "plugins", "../x",
      setup=(("write", "b.toml", 'extends = "demo"\nplugins = ["../x"]\n'),)))
add(C("validate-extends-base-bad-key", "validate a.toml", "error", "base.toml", "substepz",
      setup=(("write", "base.toml", '[sim]\nsubstepz = 3\n'),
             ("write", "a.toml", 'extends = "base.toml"\nname = "a"\n'))), )
add(C("validate-unicode-digit-duration", "validate {S} --set duration=１", "error", "duration"))

# ---- run: options --------------------------------------------------------------------------------
for tag, val in BAD_NUMBERS.items():
    add(C(f"run-duration-{tag}", f"run {{S}} --duration {val} -q", "error", "--duration", "duration"))
add(C("run-duration-underscore", "run {S} --duration 0_05 -q", "ok|error", "--duration"))
add(C("run-duration-unicode-digits", "run {S} --duration ٠.٠٥ -q", "ok|error", "--duration"))
add(C("run-duration-fullwidth", "run {S} --duration ０.０５ -q", "ok|error", "--duration"))
add(C("run-duration-twice", "run {S} --duration 0.05 --duration 0.06 -q", "ok|error", "--duration"))
add(C("run-unknown-controller", "run {S} -c NOPE -q", "error", "NOPE"))
add(C("run-unknown-option", "run {S} --durations 1", "error", "--durations"))
add(C("run-backend-bogus", "run {S} --backend gpu " + SHORT, "error", "--backend", "gpu"))
add(C("run-precision-without-c", "run {S} --precision float32 " + SHORT, "error", "--precision"))
add(C("run-precision-bogus", "run {S} --backend c --precision float16 " + SHORT, "error", "--precision", "float16"))
add(C("run-backend-c", "run {S} --backend c " + SHORT, "ok|fail", "gcc"))
add(C("run-backend-c-float32-json", "run {S} --backend c --precision float32 --json o.json " + SHORT, "ok|fail",
      "gcc", check="float32_json"))
add(C("run-dcarc-backend-c", "run dcarc-case1-set1 -c DCARC1 --backend c " + SHORT, "ok|fail", "gcc"))
add(C("run-json-is-scenario", "run {S} --json {S} " + SHORT, "error", "s.toml"))
add(C("run-json-symlink-to-scenario", "run {S} --json ln.json " + SHORT, "error", "s.toml", "ln.json",
      setup=(("symlink", "s.toml", "ln.json"),)))
add(C("run-json-hardlink-to-scenario", "run {S} --json hl.json " + SHORT, "error", "s.toml", "hl.json",
      setup=(("hardlink", "s.toml", "hl.json"),)))
add(C("run-json-is-base-of-chain", "run {CHILD} --json {BASE} " + SHORT, "error", "base.toml"))
add(C("run-out-is-scenario-dir", "run {S} --out . " + SHORT, "ok|error", "."))
add(C("run-out-is-file", "run {S} --out {LOG} " + SHORT, "error", "run.csv"))
add(C("run-out-under-file", "run {S} --out run.csv/sub " + SHORT, "error", "run.csv"))
add(C("run-json-in-missing-dir", "run {S} --json nodir/o.json " + SHORT, "ok|error", "nodir"))
add(C("run-json-dir-next-to-json-py", "run {S} --json o.json " + SHORT, "ok", setup=(("write", "json.py", "x = 1\n"),)))
add(C("run-json-directory", "run {S} --json d " + SHORT, "error", "d", setup=(("mkdir", "d"),)))
add(C("run-json-dev-full", "run {S} --json /dev/full " + SHORT, "fail", "/dev/full"))
add(C("run-json-dev-null", "run {S} --json /dev/null " + SHORT, "ok"))
add(C("run-json-readonly-dir", "run {S} --json ro/o.json " + SHORT, "error", "ro",
      setup=(("mkdir", "ro"), ("chmod", "ro", 0o555)), tags=("root-skips",)))
add(C("run-out-readonly-parent", "run {S} --out ro/o " + SHORT, "error", "ro",
      setup=(("mkdir", "ro"), ("chmod", "ro", 0o555)), tags=("root-skips",)))
add(C("run-json-fifo-unread", "run {S} --json ff " + SHORT, "fail|error", "ff", setup=(("fifo", "ff"),)))
add(C("run-json-long-name", "run {S} --json " + "j" * 300 + ".json " + SHORT, "error", "jjjj"))
add(C("run-out-long-name", "run {S} --out " + "o" * 300 + " " + SHORT, "error", "oooo"))
add(C("run-json-stdout-closed", "run {S} --json - " + SHORT, "fail", "stdout", "standard output", mode="closed-stdout"))
add(C("run-table-head1", "run {S} " + SHORT, "ok", mode="head1"))
add(C("run-json-head1", "run {S} --json - " + SHORT, "ok|fail", mode="head1"))
add(C("run-closed-stderr", "run {S} " + SHORT, "ok", mode="closed-stderr"))
add(C("run-out-keeps-user-files", "run {S} --out o " + SHORT, "ok|error", "--out o",
      setup=(("mkdir", "o"), ("write", "o/.mine", "keep"), ("write", "o/notes.txt", "keep"), ("mkdir", "o/sub"),
             ("write", "o/sub/x", "keep"), ("chmod", "o/sub", 0o700))))
add(C("run-out-twice-at-once", "run {S} --out o " + SHORT, "ok", mode="twice", check="out_complete"))
add(C("run-json-twice-at-once", "run {S} --json o.json " + SHORT, "ok", mode="twice", check="json_list"))
add(C("run-out-sigint", "run {S} --out o --duration 30 -q", "int", mode="sigint:4"))
add(C("run-out-sigterm", "run {S} --out o --duration 30 -q", "term", mode="sigterm:4"))
add(C("run-json-sigint-keeps-old", "run {S} --json old.json --duration 30 -q", "int",
      setup=(("write", "old.json", "[]\n"),), mode="sigint:4"))
add(C("run-set-huge-duration", "run {S} --set duration=1e308 -q", "error", "duration"))
add(C("run-set-substeps-huge", "run {S} --set sim.substeps=100000000 --duration 10 -q", "error", "substeps"))
add(C("run-set-Ts-tiny", "run {S} --set sim.Ts=1e-12 " + SHORT, "error", "Ts", "memory", "sim"))
add(C("run-controller-and-name-collide", "run c.toml " + SHORT, "error", "A/B", "A_B",
      setup=(("write", "c.toml", 'extends = "demo"\n[[controllers]]\nname = "A/B"\npreset = "PID"\n'
              '[[controllers]]\nname = "A_B"\npreset = "PID"\n'),)))
add(C("run-gantry-unknown-axis", "run gantry-circle --set axes[Z].controllers[PID].params.kp=1 " + SHORT, "error", "Z", "axes"))
add(C("run-gantry-path-speed-nan", "run gantry-circle --set path.speed=nan " + SHORT, "error", "speed"))
add(C("run-gantry-path-speed-huge", "run gantry-circle --set path.speed=1e300 " + SHORT, "error", "speed"))
add(C("run-gantry-short", "run gantry-circle -c PID " + SHORT, "ok"))
add(C("run-gantry-out", "run gantry-corner -c PID --out g " + SHORT, "ok"))
add(C("run-stdin-scenario", "run - " + SHORT, "ok|error", "-", stdin=b'extends = "demo"\n'))
add(C("run-crlf-scenario", "run u.toml " + SHORT, "ok", setup=(("derive", "S", "u.toml", "crlf"),)))
add(C("run-table-reference-bad-csv", "run t.toml " + SHORT, "error", "traj.csv",
      setup=(("write", "traj.csv", "t,x\n0,0\n0.1,nan\n0.05,0.2\n"),
             ("write", "t.toml", 'extends = "demo"\n[reference]\ntype = "table"\nfile = "traj.csv"\n'))))
add(C("run-table-reference-missing", "run t.toml " + SHORT, "error", "nofile.csv",
      setup=(("write", "t.toml", 'extends = "demo"\n[reference]\ntype = "table"\nfile = "nofile.csv"\n'),)))

# ---- reproduce ---------------------------------------------------------------------------------
add(C("reproduce-unknown-paper", "reproduce nature", "error", "nature"))
add(C("reproduce-duration-nan", "reproduce padob --duration nan -q", "error", "--duration"))
add(C("reproduce-duration-negative", "reproduce padob --duration -1 -q", "error", "--duration"))
add(C("reproduce-out-is-file", "reproduce padob --out {LOG} --duration 0.05 -q", "error", "run.csv"))
add(C("reproduce-padob-too-short", "reproduce padob --out r --duration 0.05 -q", "error", "duration"))
add(C("reproduce-json-stdout-closed", "reproduce gantry --json - --out r --duration 0.05 -q", "fail",
      "stdout", "standard output", mode="closed-stdout"))
add(C("reproduce-json-dev-full", "reproduce gantry --json /dev/full --out r --duration 0.05 -q", "fail", "/dev/full",
      timeout=400))
add(C("reproduce-gantry-short", "reproduce gantry --out r --duration 0.05 -q", "ok", timeout=400))
add(C("reproduce-padob-users-dir", "reproduce padob --out r --duration 2 -q", "ok|error", "--out r",
      setup=(("mkdir", "r"), ("write", "r/.keep", ""), ("write", "r/mine.txt", "x")), timeout=300))

# ---- analyze -------------------------------------------------------------------------------------
for tag, val in [("nan", "nan"), ("inf", "inf"), ("huge", "1e308"), ("neg-zero", "-0"), ("word", "fast")]:
    add(C(f"analyze-velocity-{tag}", f"analyze {{S}} --velocity {val} -q", "ok|error", "--velocity", "velocity"))
add(C("analyze-measure-and-frf", "analyze {S} --measure --plant-frf {FRF} -q", "error", "--measure", "--plant-frf"))
add(C("analyze-frf-missing", "analyze {S} --plant-frf nofrf.csv -q", "error", "nofrf.csv"))
add(C("analyze-frf-empty", "analyze {S} --plant-frf e.csv -q", "error", "e.csv", setup=(("write", "e.csv", ""),)))
add(C("analyze-frf-header-only", "analyze {S} --plant-frf e.csv -q", "error", "e.csv",
      setup=(("write", "e.csv", "f_hz,magnitude,phase_deg\n"),)))
add(C("analyze-frf-nan-row", "analyze {S} --plant-frf e.csv -q", "error", "e.csv",
      setup=(("derive", "FRF", "e.csv", "nan_row"),)))
add(C("analyze-frf-not-increasing", "analyze {S} --plant-frf e.csv -q", "error", "e.csv", "f_hz",
      setup=(("derive", "FRF", "e.csv", "swap_rows"),)))
add(C("analyze-frf-duplicate-column", "analyze {S} --plant-frf e.csv -q", "error", "e.csv",
      setup=(("derive", "FRF", "e.csv", "dup_first_col"),)))
add(C("analyze-frf-missing-column", "analyze {S} --plant-frf e.csv -q", "error", "e.csv",
      setup=(("write", "e.csv", "f_hz,magnitude\n10,1e-3\n100,1e-5\n200,1e-6\n"),)))
add(C("analyze-frf-no-coherence", "analyze {S} --plant-frf e.csv -q", "ok", setup=(("derive", "FRF", "e.csv", "drop_last_col"),)))
add(C("analyze-frf-extra-column", "analyze {S} --plant-frf e.csv -q", "ok|error", "e.csv",
      setup=(("derive", "FRF", "e.csv", "extra_col"),)))
add(C("analyze-frf-above-nyquist", "analyze {S} --plant-frf e.csv -q", "error", "e.csv", "nyquist",
      setup=(("write", "e.csv", "f_hz,magnitude,phase_deg\n10,1e-3,-180\n100,1e-5,-180\n99999,1e-9,-180\n"),)))
add(C("analyze-frf-negative-magnitude", "analyze {S} --plant-frf e.csv -q", "error", "e.csv", "magnitude",
      setup=(("write", "e.csv", "f_hz,magnitude,phase_deg\n10,-1e-3,-180\n100,1e-5,-180\n200,1e-6,-180\n"),)))
add(C("analyze-frf-coherence-2", "analyze {S} --plant-frf e.csv -q", "error", "e.csv", "coherence",
      setup=(("write", "e.csv", "f_hz,magnitude,phase_deg,coherence\n10,1e-3,-180,2\n100,1e-5,-180,2\n200,1e-6,-180,2\n"),)))
add(C("analyze-frf-binary", "analyze {S} --plant-frf e.csv -q", "error", "e.csv",
      setup=(("write", "e.csv", bytes(range(256)) * 4),)))
add(C("analyze-frf-utf16", "analyze {S} --plant-frf e.csv -q", "error|ok", "e.csv", setup=(("derive", "FRF", "e.csv", "utf16"),)))
add(C("analyze-frf-bom", "analyze {S} --plant-frf e.csv -q", "ok|error", "e.csv", setup=(("derive", "FRF", "e.csv", "bom"),)))
add(C("analyze-frf-crlf", "analyze {S} --plant-frf e.csv -q", "ok", setup=(("derive", "FRF", "e.csv", "crlf"),)))
add(C("analyze-frf-directory", "analyze {S} --plant-frf d -q", "error", "d", setup=(("mkdir", "d"),)))
add(C("analyze-frf-fifo", "analyze {S} --plant-frf ff -q", "error", "ff", setup=(("fifo", "ff"),)))
add(C("analyze-frf-ok", "analyze {S} --plant-frf {FRF} -q", "ok"))
add(C("analyze-frf-json-is-frf", "analyze {S} --plant-frf {FRF} --json {FRF} -q", "error", "frf.csv"))
add(C("analyze-out-is-frf", "analyze {S} --plant-frf {FRF} --out {FRF} -q", "error", "frf.csv"))
add(C("analyze-padob-named", "analyze padob-case1 -c PADOB -q", "error", "PADOB"))
add(C("analyze-measure-flex-unstable", "analyze dcarc-case1-set1 -c PID --measure -q "
      "--set 'plant.flexible={{frequency=200.0, sensor=\"load\"}}'", "ok|error|fail", check="unstable_measure"))
add(C("analyze-json-stdout-closed", "analyze {S} --json - -q", "fail", "stdout", "standard output", mode="closed-stdout"))
add(C("analyze-out-twice", "analyze {S} --out a -q", "ok", mode="twice"))
add(C("analyze-set-flex-nan", "analyze {S} --set plant.flexible.frequency=nan -q", "error", "frequency", "flexible"))

# ---- identify motion -------------------------------------------------------------------------------
IM = "identify motion {LOG} -q"
add(C("im-ok", IM, "ok"))
add(C("im-missing-file", "identify motion none.csv -q", "error", "none.csv"))
add(C("im-directory", "identify motion d -q", "error", "d", setup=(("mkdir", "d"),)))
add(C("im-symlink-loop", "identify motion l.csv -q", "error", "l.csv", setup=(("symlink", "l.csv", "l.csv"),)))
add(C("im-fifo", "identify motion ff.csv -q", "error", "ff.csv", setup=(("fifo", "ff.csv"),)))
add(C("im-empty", "identify motion e.csv -q", "error", "e.csv", setup=(("write", "e.csv", ""),)))
add(C("im-binary", "identify motion e.csv -q", "error", "e.csv", setup=(("write", "e.csv", bytes(range(256)) * 40),)))
add(C("im-utf16", "identify motion e.csv -q", "error|ok", "e.csv", setup=(("derive", "LOG", "e.csv", "utf16"),)))
add(C("im-bom", "identify motion e.csv -q", "ok|error", "e.csv", setup=(("derive", "LOG", "e.csv", "bom"),)))
add(C("im-crlf", "identify motion e.csv -q", "ok", setup=(("derive", "LOG", "e.csv", "crlf"),)))
add(C("im-latin1", "identify motion e.csv -q", "error", "e.csv", setup=(("write", "e.csv", b"t,x,u\n0,0,\xe9\n"),)))
add(C("im-missing-column", "identify motion e.csv -q", "error", "e.csv", "u",
      setup=(("derive", "LOG", "e.csv", "drop_last_col"),)))
add(C("im-extra-column", "identify motion e.csv -q", "ok", setup=(("derive", "LOG", "e.csv", "extra_col"),)))
add(C("im-duplicate-column", "identify motion e.csv -q", "error", "e.csv", "t",
      setup=(("derive", "LOG", "e.csv", "dup_first_col"),)))
add(C("im-nan-row", "identify motion e.csv -q", "error", "e.csv", "row",
      setup=(("derive", "LOG", "e.csv", "nan_row"),)))
add(C("im-inf-row", "identify motion e.csv -q", "error", "e.csv", "row",
      setup=(("derive", "LOG", "e.csv", "inf_row"),)))
add(C("im-time-not-increasing", "identify motion e.csv -q", "error", "e.csv", "t",
      setup=(("derive", "LOG", "e.csv", "swap_rows"),)))
add(C("im-time-repeated", "identify motion e.csv -q", "error", "e.csv", "t",
      setup=(("derive", "LOG", "e.csv", "repeat_row"),)))
add(C("im-short-row", "identify motion e.csv -q", "error", "e.csv", "row",
      setup=(("derive", "LOG", "e.csv", "short_row"),)))
add(C("im-text-cell", "identify motion e.csv -q", "error", "e.csv", "row",
      setup=(("derive", "LOG", "e.csv", "text_cell"),)))
add(C("im-hex-cell", "identify motion e.csv -q", "error", "e.csv",
      setup=(("derive", "LOG", "e.csv", "hex_cell"),)))
add(C("im-header-only", "identify motion e.csv -q", "error", "e.csv", setup=(("write", "e.csv", "t,x,u\n"),)))
add(C("im-three-rows", "identify motion e.csv -q", "error", "e.csv",
      setup=(("write", "e.csv", "t,x,u\n0,0,0\n0.001,0.001,1\n0.002,0.003,0\n"),)))
add(C("im-constant-position", "identify motion e.csv -q", "error", "e.csv", "move", "travel",
      setup=(("derive", "LOG", "e.csv", "const_x"),)))
add(C("im-times-scaled-1e290", "identify motion e.csv -q", "error", "e.csv", "sample",
      setup=(("derive", "LOG", "e.csv", "t_1e290"),)))
add(C("im-positions-1e300", "identify motion e.csv -q", "error", "e.csv", "position", timeout=60,
      setup=(("derive", "LOG", "e.csv", "x_1e300"),)))
add(C("im-input-1e308", "identify motion e.csv -q", "error", "e.csv", "input",
      setup=(("derive", "LOG", "e.csv", "u_1e308"),)))
add(C("im-column-rename", "identify motion e.csv --time time --position pos --input force -q", "ok",
      setup=(("derive", "LOG", "e.csv", "rename_cols"),)))
add(C("im-column-not-there", IM + " --time tt", "error", "tt"))
add(C("im-same-column-twice", IM + " --time t --position t", "error", "t", "--position"))
for opt, val, names in [("--pitch", "nan", ("--pitch",)), ("--pitch", "-0.05", ("--pitch",)),
                        ("--pitch", "1e-300", ("--pitch",)), ("--pitch", "1e300", ("--pitch",)),
                        ("--harmonics", "0", ("--harmonics",)), ("--harmonics", "101", ("--harmonics",)),
                        ("--harmonics", "2.5", ("--harmonics",)), ("--harmonics", "auto", ("--harmonics",)),
                        ("--kf", "0", ("--kf",)), ("--kf", "nan", ("--kf",)), ("--kf", "-69", ("--kf",)),
                        ("--cutoff", "0", ("--cutoff",)), ("--cutoff", "1e9", ("--cutoff",)),
                        ("--cutoff", "inf", ("--cutoff",)), ("--min-speed", "-1", ("--min-speed",)),
                        ("--min-speed", "1e9", ("--min-speed", "speed")), ("--u-max", "0", ("--u-max",)),
                        ("--u-max", "nan", ("--u-max",)), ("--units", "kN", ("--units",)),
                        ("--input-timing", "later", ("--input-timing",)), ("--controller", "PID", ("--controller", "PID"))]:
    add(C(f"im{opt}-{val}", f"{IM} {opt} {val}", "error", *names, opt.strip("-").replace("-", "_")))
add(C("im-pitch-harmonics-100", IM + " --pitch 0.05 --harmonics 100", "ok|error", "--harmonics"))
add(C("im-harmonics-without-pitch", IM + " --harmonics 5", "ok|error", "--pitch"))
add(C("im-controller-dcarc1", IM + " --pitch 0.05 --units V --kf 69 --controller DCARC1", "ok"))
add(C("im-scenario-out-no-base", IM + " --scenario-out n.toml", "error", "--base"))
add(C("im-scenario-out-is-log", IM + " --base demo --scenario-out {LOG}", "error", "run.csv"))
add(C("im-scenario-out-is-base", IM + " --base {S} --scenario-out {S}", "error", "s.toml"))
add(C("im-json-is-log", IM + " --json {LOG}", "error", "run.csv"))
add(C("im-json-equals-scenario-out", IM + " --base demo --scenario-out n.toml --json n.toml", "error", "n.toml"))
add(C("im-base-missing", IM + " --base nothere.toml --scenario-out n.toml", "error", "nothere.toml"))
add(C("im-base-chain-output", IM + " --base {CHILD} --scenario-out {BASE}", "error", "base.toml"))
add(C("im-base-ok", IM + " --pitch 0.05 --base {S} --scenario-out n.toml", "ok", check="toml_validates:n.toml"))
add(C("im-npz-ok", "identify motion {NPZ} -q", "ok"))
add(C("im-npz-truncated", "identify motion t.npz -q", "error", "t.npz", setup=(("derive", "NPZ", "t.npz", "truncate"),)))
add(C("im-npz-not-zip", "identify motion t.npz -q", "error", "t.npz", setup=(("write", "t.npz", "not a zip\n"),)))
add(C("im-json-stdout-closed", IM + " --json -", "fail", "stdout", "standard output", mode="closed-stdout"))
add(C("im-json-dev-full", IM + " --json /dev/full", "fail", "/dev/full"))
add(C("im-head1", IM, "ok", mode="head1"))
add(C("im-big-log", "identify motion big.csv -q", "ok|error", "big.csv", setup=(("derive", "LOG", "big.csv", "repeat_x20"),),
      timeout=120))

# ---- identify cogging ---------------------------------------------------------------------------------
IC = "identify cogging {MAP} -q"
add(C("ic-ok", IC, "ok"))
add(C("ic-missing-column", "identify cogging e.csv -q", "error", "e.csv", "force",
      setup=(("derive", "MAP", "e.csv", "drop_last_col"),)))
add(C("ic-nan-row", "identify cogging e.csv -q", "error", "e.csv", "row", setup=(("derive", "MAP", "e.csv", "nan_row"),)))
add(C("ic-not-increasing", "identify cogging e.csv -q", "error|ok", "e.csv", "position",
      setup=(("derive", "MAP", "e.csv", "swap_rows"),)))
add(C("ic-duplicate-position", "identify cogging e.csv -q", "error|ok", "e.csv", "position",
      setup=(("derive", "MAP", "e.csv", "repeat_row"),)))
add(C("ic-duplicate-column", "identify cogging e.csv -q", "error", "e.csv",
      setup=(("derive", "MAP", "e.csv", "dup_first_col"),)))
add(C("ic-empty", "identify cogging e.csv -q", "error", "e.csv", setup=(("write", "e.csv", ""),)))
add(C("ic-utf16", "identify cogging e.csv -q", "error|ok", "e.csv", setup=(("derive", "MAP", "e.csv", "utf16"),)))
add(C("ic-bom", "identify cogging e.csv -q", "ok|error", "e.csv", setup=(("derive", "MAP", "e.csv", "bom"),)))
add(C("ic-crlf", "identify cogging e.csv -q", "ok", setup=(("derive", "MAP", "e.csv", "crlf"),)))
add(C("ic-force-1e300", "identify cogging e.csv -q", "error", "e.csv", "force",
      setup=(("derive", "MAP", "e.csv", "col2_1e300"),)))
add(C("ic-constant-force", "identify cogging e.csv -q", "error|ok", "e.csv", "force",
      setup=(("derive", "MAP", "e.csv", "col2_const"),), check="no_cogging_claimed"))
add(C("ic-short-map", "identify cogging e.csv --pitch 0.05 -q", "error", "e.csv", "pitch",
      setup=(("derive", "MAP", "e.csv", "first_20"),)))
add(C("ic-large-map", "identify cogging big.csv -q", "ok", setup=(("synth_map", "big.csv", 300_000),), timeout=120))
for opt, val in [("--pitch", "0"), ("--pitch", "nan"), ("--pitch", "-1"), ("--pitch", "1e300"), ("--pitch", "1e-300"),
                 ("--pitch", "autoo"), ("--harmonics", "0"), ("--harmonics", "-3"), ("--harmonics", "1e3"),
                 ("--harmonics", "100000"), ("--harmonics", "3.5")]:
    add(C(f"ic{opt}-{val}", f"{IC} {opt} {val}", "error", opt, opt.strip("-")))
add(C("ic-json-is-map", IC + " --json {MAP}", "error", "map.csv"))
add(C("ic-scenario-out-equals-json", IC + " --base demo --scenario-out x.toml --json x.toml", "error", "x.toml"))
add(C("ic-base-without-scenario-out", IC + " --base demo", "error", "--scenario-out"))
add(C("ic-scenario-out-ok", IC + " --base {S} --scenario-out n.toml", "ok", check="toml_validates:n.toml"))
add(C("ic-scenario-out-into-extends-base", IC + " --base {CHILD} --scenario-out {BASE}", "error", "base.toml"))
add(C("ic-json-stdout-closed", IC + " --json -", "fail", "stdout", "standard output", mode="closed-stdout"))
add(C("ic-column-options", "identify cogging e.csv --position p --force f -q", "ok",
      setup=(("derive", "MAP", "e.csv", "rename_pf"),)))

# ---- experiment ------------------------------------------------------------------------------------------
BF = "experiment blocked-force {S} -q"
add(C("bf-ok", BF + " --out m.csv", "ok"))
add(C("bf-stdout-closed", BF, "fail", "stdout", "standard output", mode="closed-stdout"))
add(C("bf-head1", BF, "ok", mode="head1"))
add(C("bf-out-is-scenario", BF + " --out {S}", "error", "s.toml"))
add(C("bf-out-dev-full", BF + " --out /dev/full", "fail", "/dev/full"))
for opt, val in [("--start", "nan"), ("--stop", "inf"), ("--step", "0"), ("--step", "-0.001"), ("--step", "1e-12"),
                 ("--step", "1e300"), ("--noise", "-1"), ("--noise", "1e308"), ("--noise", "nan"), ("--seed", "-1"),
                 ("--seed", "1.5"), ("--seed", "1e30")]:
    add(C(f"bf{opt}-{val}", f"{BF} {opt} {val} --out m.csv", "error", opt))
add(C("bf-start-after-stop", BF + " --start 0.3 --stop 0.1 --out m.csv", "error", "--start", "--stop"))
add(C("bf-negative-e-notation", BF + " --start -5e-3 --stop 0.1 --out m.csv", "ok"))
add(C("bf-set-unknown", BF + " --set plant.nosuch=1 --out m.csv", "error", "plant.nosuch"))

EX = "experiment excitation {S} -q"
add(C("ex-ok-small", EX + " --speeds 0.1,0.2 --stroke 0.05 --out e.csv", "ok"))
for opt, val in [("--speeds", "nan"), ("--speeds", ""), ("--speeds", "0.1,,0.2"), ("--speeds", "0"),
                 ("--speeds", "1e300"), ("--speeds", "-0.1"), ("--speeds", "fast"), ("--stroke", "0"),
                 ("--stroke", "1e308"), ("--stroke", "nan"), ("--accel", "0"), ("--accel", "inf"),
                 ("--bandwidth", "1e-300"), ("--bandwidth", "1e9"), ("--bandwidth", "nan"), ("--seed", "x")]:
    flagged = opt == "--bandwidth" and val in ("1e-300", "1e9")  # documented: run, and the log flagged
    add(C(f"ex{opt}-{val or 'empty'}", f"{EX} {opt} '{val}' --out e.csv", "ok|error|fail" if flagged else "error", opt,
          check="flagged:e.csv" if flagged else ""))
add(C("ex-npz-wrong-suffix", EX + " --speeds 0.1 --stroke 0.05 --out e.csv --npz r.bin", "error", "--npz", "r.bin",
      setup=(("write", "r.bin.npz", "mine"), ("write", "r.npz", "mine"))))
add(C("ex-npz-dev-full", EX + " --speeds 0.1 --stroke 0.05 --out e.csv --npz /dev/full", "error|fail", "/dev/full"))
add(C("ex-npz-equals-out", EX + " --speeds 0.1 --stroke 0.05 --out e.npz --npz e.npz", "error", "e.npz"))
add(C("ex-out-is-scenario", EX + " --speeds 0.1 --stroke 0.05 --out {S}", "error", "s.toml"))
add(C("ex-out-is-log-overwrite", EX + " --speeds 0.1 --stroke 0.05 --out {LOG}", "ok", may_write=("run.csv",)))
add(C("ex-stdout-closed", EX + " --speeds 0.1 --stroke 0.05", "fail", "stdout", "standard output", mode="closed-stdout"))
add(C("ex-sigint", EX + " --out e.csv", "int", setup=(("write", "e.csv", "mine\n"),), mode="sigint:3"))
add(C("ex-stroke-beyond-travel", EX + " --speeds 0.1 --stroke 50 --out e.csv", "error", "--stroke", "travel"))

FR = "experiment frf {S} -q"
add(C("frf-ok", FR + " --periods 2 --out f.csv", "ok"))
for opt, val in [("--f-lo", "0"), ("--f-lo", "nan"), ("--f-hi", "1e9"), ("--f-hi", "-1"), ("--periods", "0"),
                 ("--periods", "1e9"), ("--periods", "2.5"), ("--velocity", "nan"), ("--velocity", "1e308"),
                 ("--seed", "-1")]:
    add(C(f"frf{opt}-{val}", f"{FR} {opt} {val} --out f.csv", "error", opt, opt.strip("-").replace("-", "_")))
add(C("frf-lo-above-hi", FR + " --f-lo 500 --f-hi 100 --out f.csv", "error", "--f-lo", "--f-hi", "f_lo", "f_hi"))
add(C("frf-controller-padob", "experiment frf padob-case1 -c PADOB --periods 2 -q --out f.csv", "error", "PADOB"))
add(C("frf-unknown-controller", FR + " -c NOPE --out f.csv", "error", "NOPE"))
add(C("frf-out-is-frf-input", "analyze {S} --plant-frf {FRF} --json - -q", "ok"))
add(C("frf-head1", FR + " --periods 2", "ok", mode="head1"))
add(C("experiment-unknown-what", "experiment step {S}", "error", "step"))

# ---- design ----------------------------------------------------------------------------------------------
DS = "design {S} -q"
add(C("design-ok", DS + " -c PID --bandwidth 30", "ok"))
add(C("design-no-controller", DS, "error", "--controller"))
add(C("design-unknown-preset", DS + " -c FOO", "error", "FOO"))
for val in ["0", "-5", "nan", "inf", "1e308", "1e-300", "99999"]:
    add(C(f"design-bandwidth-{val}", f"{DS} -c PID --bandwidth {val}", "error", "--bandwidth", "bandwidth"))
add(C("design-harmonics-bad", DS + " -c DCARC1 --harmonics -1", "error", "--harmonics"))
add(C("design-harmonics-huge", DS + " -c DCARC1 --harmonics 100000", "error", "--harmonics"))
add(C("design-pitch-nan", DS + " -c DCARC1 --pitch nan", "error", "--pitch"))
add(C("design-from-estimate-missing", DS + " -c PID --from-estimate no.json", "error", "no.json"))
add(C("design-from-estimate-not-json", DS + " -c PID --from-estimate {LOG}", "error", "run.csv"))
add(C("design-from-estimate-list", DS + " -c PID --from-estimate l.json", "error", "l.json", setup=(("write", "l.json", "[1,2]"),)))
add(C("design-from-estimate-nan-mass", DS + " -c PID --from-estimate m.json", "error", "m.json", "mass",
      setup=(("derive", "EST", "m.json", "json_mass_nan"),)))
add(C("design-from-estimate-ok", DS + " -c DCARC1 --from-estimate {EST}", "ok"))
add(C("design-scenario-out-is-scenario", DS + " -c PID --scenario-out {S}", "error", "s.toml"))
add(C("design-json-equals-scenario-out", DS + " -c PID --scenario-out n.toml --json n.toml", "error", "n.toml"))
add(C("design-name-without-scenario-out", DS + " -c PID --name X", "error", "--name", "--scenario-out"))
add(C("design-name-empty", DS + " -c PID --scenario-out n.toml --name ''", "error", "--name"))
add(C("design-name-slash", DS + " -c PID --scenario-out n.toml --name a/b", "ok|error", "--name"))
add(C("design-scenario-out-ok", DS + " -c PID --bandwidth 30 --scenario-out n.toml", "ok", check="toml_validates:n.toml"))
add(C("design-scenario-out-into-chain", "design {CHILD} -c PID -q --scenario-out {BASE}", "error", "base.toml"))

# ---- export ----------------------------------------------------------------------------------------------
add(C("export-unknown-format", "export rust {S}", "error", "rust"))
add(C("export-ok", "export c {S} --out t -q", "ok|fail", "gcc"))
add(C("export-out-is-file", "export c {S} --out {LOG} -q", "error", "run.csv"))
add(C("export-precision-bad", "export c {S} --out t --precision half -q", "error", "--precision", "half"))
add(C("export-json-without-bench", "export c {S} --out t --json x.json -q", "ok|error", "--json", "--bench"))
add(C("export-into-users-dir", "export c {S} --out t -q", "ok|fail|error", "gcc", "--out t",
      setup=(("mkdir", "t"), ("write", "t/main.c", "int main(void){return 0;}\n"), ("write", "t/.gitignore", "*.o\n"))))
add(C("export-dcarc-fast-name", "export c dcarc-case1-set1 -c DCARC1-fast --out t -q", "ok|fail", "gcc"))
add(C("export-padob-float32", "export c padob-case1 -c PADOB --out t --precision float32 -q", "ok|fail", "gcc"))
add(C("export-unknown-controller", "export c {S} -c NOPE --out t -q", "error", "NOPE"))
add(C("export-out-twice", "export c {S} --out t -q", "ok|fail", mode="twice"))

# ---- sweep -----------------------------------------------------------------------------------------------
add(C("sweep-ok", SWEEP + " --json o.json", "ok"))
add(C("sweep-missing", "sweep no.toml -q", "error", "no.toml"))
add(C("sweep-unknown-builtin", "sweep dcarc-case9-robust -q", "error", "dcarc-case9-robust"))
add(C("sweep-builtin-store-is-scenario", "sweep dcarc-case1-robust --store {S} -q", "error", "s.toml"))
add(C("sweep-workers-0", SWEEP + " -j 0", "error", "--workers", "-j"))
add(C("sweep-workers-huge", SWEEP + " -j 100000", "error|ok", "--workers", "-j"))
add(C("sweep-workers-word", "sweep {SW} -j many -q", "error", "--workers", "-j", "many"))
add(C("sweep-store-is-sweepfile", SWEEP + " --store {SW}", "error", "sw.toml"))
add(C("sweep-store-is-json", SWEEP + " --store st.sqlite --json st.sqlite", "error", "st.sqlite"))
add(C("sweep-store-not-sqlite", SWEEP + " --store {LOG}", "error", "run.csv"))
add(C("sweep-store-empty-file", SWEEP + " --store e.sqlite", "ok|error", "e.sqlite", setup=(("write", "e.sqlite", ""),),
      may_write=("e.sqlite",)))   # an empty file holds nothing to lose: SQLite takes it as a new database
add(C("sweep-store-directory", SWEEP + " --store d", "error", "d", setup=(("mkdir", "d"),)))
add(C("sweep-store-dev-full", SWEEP + " --store /dev/full", "error|fail", "/dev/full"))
add(C("sweep-store-readonly", SWEEP + " --store ro.sqlite", "error", "ro.sqlite",
      setup=(("sqlite", "ro.sqlite"), ("chmod", "ro.sqlite", 0o444)), tags=("root-skips",)))
add(C("sweep-store-twice-at-once", SWEEP + " --store st.sqlite", "ok", mode="twice"))
add(C("sweep-out-twice-at-once", SWEEP + " --out so", "ok", mode="twice"))
add(C("sweep-json-stdout-closed", SWEEP + " --json -", "fail", "stdout", "standard output", mode="closed-stdout"))
add(C("sweep-sigint-resume", SWEEP + " --store st.sqlite", "int|ok", mode="sigint:6"))
add(C("sweep-dask-bad-address", SWEEP + " --dask 127.0.0.1:1", "error", "127.0.0.1:1", "--dask", timeout=60))
add(C("sweep-dask-http", SWEEP + " --dask 127.0.0.1:{HTTP}", "error", "--dask", "127.0.0.1", timeout=60))
add(C("sweep-dask-garbage", SWEEP + " --dask '::::'", "error", "--dask", timeout=60))
add(C("sweep-dask-local", SWEEP + " --dask local -j 1 --json o.json", "ok", timeout=300))


def _sw(name, body, expect="error", *names, **kw):
    add(C(name, f"sweep x.toml -j 1 -q", expect, *names, setup=(("write", "x.toml", body),), **kw))


SWHEAD = 'base = "s.toml"\ncontrollers = ["PID"]\nset = { duration = 0.05 }\n'
_sw("sweep-file-no-base", 'design = "random"\nsamples = 2\n[[vary]]\npath = "plant.motor.payload"\nuniform = [0.0, 1.0]\n',
    "error", "base")
_sw("sweep-file-unknown-key", SWHEAD + 'desing = "lhs"\n', "error", "desing")
_sw("sweep-file-bad-design", SWHEAD + 'design = "magic"\nsamples = 2\n[[vary]]\npath = "plant.motor.payload"\nuniform = [0.0, 1.0]\n',
    "error", "design", "magic")
_sw("sweep-file-sobol-3", SWHEAD + 'design = "sobol"\nsamples = 3\n[[vary]]\npath = "plant.motor.payload"\nuniform = [0.0, 1.0]\n',
    "error", "samples", "sobol")
_sw("sweep-file-samples-huge", SWHEAD + 'design = "random"\nsamples = 100000000000\n[[vary]]\npath = "plant.motor.payload"\nuniform = [0.0, 1.0]\n',
    "error", "samples")
_sw("sweep-file-samples-zero", SWHEAD + 'design = "random"\nsamples = 0\n[[vary]]\npath = "plant.motor.payload"\nuniform = [0.0, 1.0]\n',
    "error", "samples")
_sw("sweep-file-grid-huge", SWHEAD + 'design = "grid"\n' + "".join(
    f'[[vary]]\npath = "plant.forces[0].phases"\nvalues = [{", ".join(str(j) for j in range(10))}]\n' for _ in range(0))
    + '[[vary]]\npath = "plant.motor.payload"\nuniform = [0.0, 1.0]\npoints = 100000\n'
    + '[[vary]]\npath = "plant.motor.viscous"\nuniform = [0.1, 1.0]\npoints = 100000\n', "error", "grid", "points", "cases")
_sw("sweep-file-empty-range", SWHEAD + 'design = "random"\nsamples = 2\n[[vary]]\npath = "plant.motor.payload"\nuniform = [1.0, 1.0]\n',
    "error", "uniform")
_sw("sweep-file-reversed-range", SWHEAD + 'design = "random"\nsamples = 2\n[[vary]]\npath = "plant.motor.payload"\nuniform = [1.0, 0.0]\n',
    "error", "uniform")
_sw("sweep-file-loguniform-zero", SWHEAD + 'design = "random"\nsamples = 2\n[[vary]]\npath = "plant.motor.payload"\nloguniform = [0.0, 1.0]\n',
    "error", "loguniform")
_sw("sweep-file-normal-negstd", SWHEAD + 'design = "random"\nsamples = 2\n[[vary]]\npath = "plant.motor.payload"\nnormal = [1.0, -1.0]\n',
    "error", "normal")
_sw("sweep-file-two-kinds", SWHEAD + 'design = "random"\nsamples = 2\n[[vary]]\npath = "plant.motor.payload"\nuniform = [0.0, 1.0]\nvalues = [1.0]\n',
    "error", "uniform", "values")
_sw("sweep-file-no-kind", SWHEAD + 'design = "random"\nsamples = 2\n[[vary]]\npath = "plant.motor.payload"\n',
    "error", "plant.motor.payload", "vary")
_sw("sweep-file-bad-path", SWHEAD + 'design = "random"\nsamples = 2\n[[vary]]\npath = "plant.motor.mas"\nuniform = [0.0, 1.0]\n',
    "error", "plant.motor.mas")
_sw("sweep-file-seed-negative", SWHEAD + 'design = "random"\nsamples = 2\nseed = -1\n[[vary]]\npath = "plant.motor.payload"\nuniform = [0.0, 1.0]\n',
    "error", "seed")
_sw("sweep-file-seed-huge", SWHEAD + 'design = "random"\nsamples = 2\nseed = 99999999999999\n[[vary]]\npath = "plant.motor.payload"\nuniform = [0.0, 1.0]\n',
    "error", "seed")
_sw("sweep-file-metric-unknown", SWHEAD + 'design = "random"\nsamples = 2\nmetrics = ["foo_e_max_um"]\n[[vary]]\npath = "plant.motor.payload"\nuniform = [0.0, 1.0]\n',
    "error", "foo_e_max_um")
_sw("sweep-file-bad-case", SWHEAD + 'design = "random"\nsamples = 2\n[[vary]]\npath = "plant.motor.mass"\nuniform = [-1.0, -0.5]\n',
    "error", "case", "mass")
_sw("sweep-file-unknown-controller", 'base = "s.toml"\ncontrollers = ["NOPE"]\ndesign = "random"\nsamples = 2\n[[vary]]\npath = "plant.motor.payload"\nuniform = [0.0, 1.0]\n',
    "error", "NOPE")
_sw("sweep-file-base-missing", 'base = "gone.toml"\ndesign = "random"\nsamples = 2\n[[vary]]\npath = "plant.motor.payload"\nuniform = [0.0, 1.0]\n',
    "error", "gone.toml")
_sw("sweep-file-base-is-self", 'base = "x.toml"\ndesign = "random"\nsamples = 2\n[[vary]]\npath = "plant.motor.payload"\nuniform = [0.0, 1.0]\n',
    "error", "x.toml", "base")
_sw("sweep-file-set-huge-encoder", SWHEAD.replace("duration = 0.05", "duration = 0.05, \"encoder.resolution\" = 1e308")
    + 'design = "random"\nsamples = 2\n[[vary]]\npath = "plant.motor.payload"\nuniform = [0.0, 1.0]\n', "error", "resolution")
_sw("sweep-file-relative-zero-base", SWHEAD + 'design = "random"\nsamples = 2\n[[vary]]\npath = "plant.motor.payload"\nuniform = [0.5, 2.0]\nrelative = true\n',
    "error|ok", "relative", "payload")
_sw("sweep-file-many-keys", SWHEAD + "".join(f"k{i} = {i}\n" for i in range(20_000)), "error", "x.toml", timeout=30)
_sw("sweep-file-integers-float", SWHEAD + 'design = "grid"\n[[vary]]\npath = "encoder.seed"\nintegers = [0.5, 3]\n',
    "error", "integers")
_sw("sweep-file-values-nan", SWHEAD + 'design = "grid"\n[[vary]]\npath = "plant.motor.payload"\nvalues = [nan]\n',
    "error", "values", "nan")
_sw("sweep-file-grid-with-samples", SWHEAD + 'design = "grid"\nsamples = 4\n[[vary]]\npath = "plant.motor.payload"\nvalues = [0.0, 1.0]\n',
    "error", "samples")
_sw("sweep-file-utf16", "", "error|ok", "x.toml", )
add(C("sweep-file-bom", "sweep y.toml -j 1 -q", "ok|error", "y.toml", setup=(("derive", "SW", "y.toml", "bom"),)))
add(C("sweep-file-crlf", "sweep y.toml -j 1 -q", "ok", setup=(("derive", "SW", "y.toml", "crlf"),)))
add(C("sweep-dask-with-store-twice-json", SWEEP + " --store a.sqlite --json a.sqlite", "error", "a.sqlite"))

# ---- tune --------------------------------------------------------------------------------------------------
add(C("tune-ok", TUNE + " --json t.json", "ok"))
add(C("tune-no-params", "tune {S} -c PID --trials 2 -q", "error", "--params"))
add(C("tune-unknown-param", "tune {S} -c PID --params kz --trials 2 --duration 0.05 -q", "error", "kz"))
add(C("tune-param-twice", "tune {S} -c PID --params kp,kp --trials 2 --duration 0.05 -q", "error", "kp"))
add(C("tune-params-empty", "tune {S} -c PID --params '' --trials 2 --duration 0.05 -q", "error", "--params"))
add(C("tune-unknown-controller", "tune {S} -c NOPE --params kp --trials 2 --duration 0.05 -q", "error", "NOPE"))
for opt, val in [("--trials", "0"), ("--trials", "-1"), ("--trials", "1e9"), ("--trials", "two"),
                 ("--duration", "1e308"), ("--duration", "nan"), ("--seed", "-1"), ("--seed", "x"),
                 ("--workers", "0"), ("--max-saturated", "2"), ("--max-saturated", "nan"), ("--max-chattering", "-1"),
                 ("--max-u", "0"), ("--max-u", "inf"), ("--min-phase-margin", "200"), ("--min-phase-margin", "nan"),
                 ("--min-gain-margin", "-5"), ("--max-sensitivity-db", "nan"), ("--aggregate", "median"),
                 ("--objective", "foo"), ("--objectives", "e_rms_um"), ("--objectives", "e_rms_um,e_rms_um"),
                 ("--objectives", "e_rms_um,foo"), ("--range", "kp=10:1"), ("--range", "kp=0:10"),
                 ("--range", "kp=nan:10"), ("--range", "kz=1:10"), ("--range", "kp"), ("--range", "kp=1:inf")]:
    tcmd = TUNE.replace("--trials 2 ", "").replace("--duration 0.05 ", "") if opt in ("--trials", "--duration") else TUNE
    if opt == "--trials":
        tcmd = TUNE.replace("--trials 2", f"--trials {val}")
    elif opt == "--duration":
        tcmd = TUNE.replace("--duration 0.05", f"--duration {val}")
    else:
        tcmd = f"{TUNE} {opt} {val}"
    add(C(f"tune{opt}-{val}", tcmd, "error", opt, val.split("=")[0] if "=" in val else opt.strip("-")))
add(C("tune-objective-and-objectives", TUNE + " --objective e_rms_um --objectives e_rms_um,chattering", "error",
      "--objective", "--objectives"))
add(C("tune-out-without-objectives", TUNE + " --out p", "error|ok", "--out", "--objectives"))
add(C("tune-aggregate-without-robust", TUNE + " --aggregate worst", "error|ok", "--aggregate", "--robust"))
add(C("tune-margins-off", TUNE + " --min-phase-margin 0 --min-gain-margin none --max-sensitivity-db 0", "ok"))
add(C("tune-margin-word", TUNE + " --min-gain-margin lots", "error", "--min-gain-margin", "lots"))
add(C("tune-storage-is-scenario", TUNE + " --storage {S}", "error", "s.toml"))
add(C("tune-storage-is-json", TUNE + " --storage t.sqlite --json t.sqlite", "error", "t.sqlite"))
add(C("tune-storage-not-sqlite", TUNE + " --storage {LOG}", "error", "run.csv"))
add(C("tune-storage-sweep-store", TUNE + " --storage st.sqlite", "error", "st.sqlite",
      setup=(("sweep_store", "st.sqlite"),)))
add(C("tune-storage-twice-at-once", TUNE + " --storage t.sqlite", "ok|error", mode="twice"))
add(C("tune-storage-dev-full", TUNE + " --storage /dev/full", "error|fail", "/dev/full"))
add(C("tune-robust-missing", TUNE + " --robust no.toml", "error", "no.toml"))
add(C("tune-robust-is-scenario", TUNE + " --robust {S}", "error", "s.toml"))
add(C("tune-robust-ok", TUNE + " --robust {SW} --aggregate worst", "ok"))
add(C("tune-evaluate-ok", TUNE + " --evaluate {SW}", "ok"))
add(C("tune-objectives-out", TUNE + " --objectives e_meas_rms_um,chattering --out p", "ok"))
add(C("tune-objectives-out-is-file", TUNE + " --objectives e_meas_rms_um,chattering --out {LOG}", "error", "run.csv"))
add(C("tune-json-stdout-closed", TUNE + " --json -", "fail", "stdout", "standard output", mode="closed-stdout"))
add(C("tune-sigint", "tune {S} -c PID --params kp,kd --trials 50 --duration 0.05 -q --storage t.sqlite", "int",
      mode="sigint:6"))
add(C("tune-padob-param", "tune padob-case1 -c PADOB --params nosuch --trials 2 --duration 0.05 -q", "error", "nosuch"))
add(C("tune-robust-builtin-objective", TUNE + " --robust dcarc-case1-robust --objective nope", "error", "nope"))

# replace the placeholder utf16 sweep case by a derived one
CASES[:] = [c for c in CASES if c.name != "sweep-file-utf16"]
add(C("sweep-file-utf16", "sweep y.toml -j 1 -q", "error|ok", "y.toml", setup=(("derive", "SW", "y.toml", "utf16"),)))
