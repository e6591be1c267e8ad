"""Run the hostile-input cases of ``cases.py`` against the ``linmotor`` command and count the
broken promises per class.

    python tests/hostile/run_cases.py [-k SUBSTRING] [-j JOBS] [--mem-gb G] [--report FILE.json]

Each case runs as a fresh process in a directory of its own (the fixtures copied in, its set-up
applied), with a time limit and an address-space cap (``RLIMIT_AS``), and is classified:

- ``traceback``: "Traceback" or "unexpected error" in its output;
- ``wrong_exit``: an exit code other than the documented one (a user mistake not 2, a success
  not 0, ...);
- ``poor_message``: an error that is not exactly one ``linmotor: error:`` line, or does not name
  the option, file or key, or any stderr line that is not linmotor's own (library warnings);
- ``silent_nonsense``: exit 0 with non-finite numbers in what it printed or wrote, or output a
  case's meaning check rejects;
- ``data_loss``: a file or directory the command did not own changed (content, mode) or vanished;
- ``unbounded``: the time limit or the memory cap hit.

Exit status: 0 when no case broke a promise, 1 otherwise.
"""

from __future__ import annotations

import argparse
import codecs
import hashlib
import http.server
import json
import os
import re
import resource
import shlex
import shutil
import signal
import socketserver
import sqlite3
import stat
import subprocess
import sys
import tempfile
import threading
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from cases import CASES, FIXTURES  # noqa: E402

CLASSES = ("traceback", "wrong_exit", "poor_message", "silent_nonsense", "data_loss", "unbounded")
CODES = {"ok": {0}, "error": {2}, "fail": {1}, "int": {130}, "term": {143}}
NONFINITE = re.compile(r"(?<![\w.\-])[-+]?(nan|inf|infinity)(?![\w])", re.IGNORECASE)
LIBRARY = re.compile(r"Warning\b|warnings\.warn|site-packages|\.py:\d+|^\s+File \"", re.IGNORECASE)
MEMORY = re.compile(r"MemoryError|out of memory|Cannot allocate memory|bad_alloc", re.IGNORECASE)
LINMOTOR = [sys.executable, "-m", "linmotor"]
#: the console script an install of this checkout makes (pip's template for its [project.scripts]
#: entry); written by :func:`console_script`
SCRIPT: list = []


def console_script(work: Path) -> list:
    """The console script that ``pip install`` writes for this checkout's ``linmotor`` entry point."""
    import tomllib

    root = Path(__file__).resolve().parents[2]
    entry = tomllib.loads((root / "pyproject.toml").read_text())["project"]["scripts"]["linmotor"]
    module, func = entry.split(":")
    script = work / "linmotor"
    script.write_text(f"import re\nimport sys\nfrom {module} import {func}\nif __name__ == '__main__':\n"
                      f"    sys.argv[0] = re.sub(r'(-script\\.pyw|\\.exe)?$', '', sys.argv[0])\n"
                      f"    sys.exit({func}())\n")
    return [sys.executable, str(script)]


# ---- fixtures ----------------------------------------------------------------------------------

def make_fixtures(d: Path) -> None:
    """The files every case starts with, made by linmotor itself."""
    def lm(*args, out=None):
        r = subprocess.run(LINMOTOR + list(args), cwd=d, capture_output=True, text=True)
        if r.returncode != 0:
            raise SystemExit(f"fixture: linmotor {' '.join(args)} failed: {r.stderr.strip()}")
        if out:
            (d / out).write_text(r.stdout)

    lm("show", "demo", "--set", "duration=0.1", out="s.toml")
    (d / "base.toml").write_text('extends = "demo"\n[plant.motor]\npayload = 0.5\n')
    (d / "child.toml").write_text('extends = "base.toml"\nname = "child"\nduration = 0.1\n')
    lm("experiment", "excitation", "demo", "--speeds", "0.1,0.2", "--stroke", "0.1", "--out", "run.csv",
       "--npz", "res.npz", "-q")
    lm("experiment", "blocked-force", "demo", "--out", "map.csv", "-q")
    lm("experiment", "frf", "s.toml", "--periods", "2", "--out", "frf.csv", "-q")
    lm("identify", "motion", "run.csv", "--pitch", "0.05", "--json", "est.json", "-q")
    (d / "sw.toml").write_text('base = "s.toml"\ncontrollers = ["PID"]\ndesign = "random"\nsamples = 2\nseed = 1\n'
                               '[set]\nduration = 0.05\n[[vary]]\npath = "plant.motor.payload"\nuniform = [0.0, 1.0]\n')
    extra = d / ".extra"
    extra.mkdir()
    shutil.copy(d / "s.toml", extra / "s.toml")
    shutil.copy(d / "sw.toml", extra / "sw.toml")
    r = subprocess.run(LINMOTOR + ["sweep", "sw.toml", "-j", "1", "-q", "--store", "sweep.sqlite"], cwd=extra,
                       capture_output=True, text=True)
    if r.returncode != 0:
        raise SystemExit(f"fixture: sweep store failed: {r.stderr.strip()}")


# ---- text transforms of a fixture (set-up "derive") -------------------------------------------

def _split(text):
    lines = text.splitlines()
    comments = [l for l in lines if l.startswith("#")]
    rest = [l for l in lines if not l.startswith("#") and l.strip()]
    return comments, rest[0], rest[1:]


def _join(comments, header, rows):
    return "\n".join(comments + [header] + rows) + "\n"


def _cells(rows):
    return [r.split(",") for r in rows]


def _scale_col(text, col, factor=None, const=False):
    c, h, rows = _split(text)
    cells = _cells(rows)
    for r in cells:
        if const:
            r[col] = cells[0][col]
        else:
            r[col] = repr(float(r[col]) * factor)
    return _join(c, h, [",".join(r) for r in cells])


def _set_cell(text, row, col, value):
    c, h, rows = _split(text)
    cells = _cells(rows)
    cells[row][col] = value
    return _join(c, h, [",".join(r) for r in cells])


def _json_mass_nan(text):
    def walk(o):
        if isinstance(o, dict):
            return {k: (float("nan") if k == "mass" and not isinstance(v, (dict, list)) else walk(v)) for k, v in o.items()}
        if isinstance(o, list):
            return [walk(v) for v in o]
        return o
    return json.dumps(walk(json.loads(text)))


def _repeat(text, times):
    c, h, rows = _split(text)
    cells = [[float(v) for v in r] for r in _cells(rows)]
    span = cells[-1][0] - cells[0][0] + (cells[1][0] - cells[0][0])
    out = []
    for k in range(times):
        out += [",".join([repr(r[0] + k * span)] + [repr(v) for v in r[1:]]) for r in cells]
    return _join(c, h, out)


TRANSFORMS = {
    "copy": lambda t: t,
    "crlf": lambda t: t.replace("\n", "\r\n"),
    "nan_row": lambda t: _set_cell(t, 10, 1, "nan"),
    "inf_row": lambda t: _set_cell(t, 10, 1, "inf"),
    "text_cell": lambda t: _set_cell(t, 10, 1, "abc"),
    "hex_cell": lambda t: _set_cell(t, 10, 1, "0x1p-3"),
    "short_row": lambda t: (lambda c, h, r: _join(c, h, r[:10] + [",".join(r[10].split(",")[:-1])] + r[11:]))(*_split(t)),
    "swap_rows": lambda t: (lambda c, h, r: _join(c, h, r[:10] + [r[11], r[10]] + r[12:]))(*_split(t)),
    "repeat_row": lambda t: (lambda c, h, r: _join(c, h, r[:11] + [r[10]] + r[11:]))(*_split(t)),
    "dup_first_col": lambda t: (lambda c, h, r: _join(c, h + "," + h.split(",")[0], [x + "," + x.split(",")[0] for x in r]))(*_split(t)),
    "drop_last_col": lambda t: (lambda c, h, r: _join(c, ",".join(h.split(",")[:-1]), [",".join(x.split(",")[:-1]) for x in r]))(*_split(t)),
    "extra_col": lambda t: (lambda c, h, r: _join(c, h + ",extra", [x + ",1" for x in r]))(*_split(t)),
    "const_x": lambda t: _scale_col(t, 1, const=True),
    "t_1e290": lambda t: _scale_col(t, 0, 1e290),
    "x_1e300": lambda t: _scale_col(t, 1, 1e300),
    "u_1e308": lambda t: _scale_col(t, 2, 1e306),
    "col2_1e300": lambda t: _scale_col(t, 1, 1e300),
    "col2_const": lambda t: _scale_col(t, 1, const=True),
    "first_20": lambda t: (lambda c, h, r: _join(c, h, r[:20]))(*_split(t)),
    "rename_cols": lambda t: (lambda c, h, r: _join(c, "time,pos,force", r))(*_split(t)),
    "rename_pf": lambda t: (lambda c, h, r: _join(c, "p,f", r))(*_split(t)),
    "repeat_x20": lambda t: _repeat(t, 20),
    "json_mass_nan": _json_mass_nan,
}


def setup_case(case, d: Path, fixtures: Path):
    for name in FIXTURES.values():
        shutil.copy(fixtures / name, d / name)
    for op in case.setup:
        kind, *args = op
        if kind == "write":
            p = d / args[0]
            p.parent.mkdir(parents=True, exist_ok=True)
            data = args[1]
            p.write_bytes(data if isinstance(data, bytes) else data.encode())
        elif kind == "mkdir":
            (d / args[0]).mkdir(parents=True, exist_ok=True)
        elif kind == "fifo":
            os.mkfifo(d / args[0])
        elif kind == "symlink":
            os.symlink(args[0], d / args[1])
        elif kind == "hardlink":
            os.link(d / args[0], d / args[1])
        elif kind == "chmod":
            os.chmod(d / args[0], args[1])
        elif kind == "huge":
            with open(d / args[0], "wb") as f:
                line = b'name = "x"\n' + b"# padding " * 10 + b"\n"
                f.write(line * (args[1] // len(line)))
        elif kind == "derive":
            src, dst, how = args
            if how == "truncate":
                b = (fixtures / FIXTURES[src]).read_bytes()
                (d / dst).write_bytes(b[: len(b) // 2])
                continue
            text = (fixtures / FIXTURES[src]).read_text()
            if how == "utf16":
                (d / dst).write_bytes(text.encode("utf-16"))
            elif how == "bom":
                (d / dst).write_bytes(codecs.BOM_UTF8 + text.encode())
            else:
                (d / dst).write_text(TRANSFORMS[how](text), newline="")
        elif kind == "synth_map":
            import numpy as np
            x = np.linspace(0.0, 0.5, args[1])
            f = 1.4 * np.sin(2 * np.pi * x / 0.05 + 0.3) + 0.5 * np.sin(4 * np.pi * x / 0.05 + 1.0)
            f += np.random.default_rng(0).normal(0, 0.05, x.size)
            (d / args[0]).write_text("position,force\n" + "".join(f"{float(a)!r},{float(b)!r}\n" for a, b in zip(x, f)))
        elif kind == "sqlite":
            con = sqlite3.connect(d / args[0])
            con.execute("CREATE TABLE mine (a)")
            con.commit()
            con.close()
        elif kind == "sweep_store":
            shutil.copy(fixtures / ".extra" / "sweep.sqlite", d / args[0])
        else:
            raise ValueError(f"unknown set-up {kind}")


# ---- snapshot for the data-loss check -------------------------------------------------------------

def snapshot(d: Path) -> dict:
    snap = {}
    for root, dirs, files in os.walk(d):
        for name in dirs + files:
            p = Path(root) / name
            rel = str(p.relative_to(d))
            st = os.lstat(p)
            if stat.S_ISLNK(st.st_mode):
                snap[rel] = ("link", os.readlink(p))
            elif stat.S_ISREG(st.st_mode):
                try:
                    h = hashlib.sha256(p.read_bytes()).hexdigest()
                except PermissionError:
                    h = "unreadable"
                snap[rel] = ("file", stat.S_IMODE(st.st_mode), h)
            elif stat.S_ISDIR(st.st_mode):
                snap[rel] = ("dir", stat.S_IMODE(st.st_mode))
            else:
                snap[rel] = ("other", stat.S_IFMT(st.st_mode))
    return snap


def lost(before: dict, after: dict, may_write) -> list[str]:
    out = []
    for rel, what in before.items():
        if any(rel == m or rel.startswith(m.rstrip("/") + "/") for m in may_write):
            continue
        if rel not in after:
            out.append(f"{rel} vanished")
        elif after[rel] != what:
            out.append(f"{rel} changed")
    return out


# ---- running one process ----------------------------------------------------------------------------

class Proc:
    def __init__(self, rc, out, err, timed_out=False, note=""):
        self.rc, self.out, self.err, self.timed_out, self.note = rc, out, err, timed_out, note


def _limits(mem_bytes, close_fd=None):
    def pre():
        resource.setrlimit(resource.RLIMIT_AS, (mem_bytes, mem_bytes))
        for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGPIPE):  # as from a terminal, even if the
            signal.signal(sig, signal.SIG_DFL)                          # runner was started in the background
        if close_fd is not None:
            os.close(close_fd)
    return pre


def _kill(p):
    try:
        os.killpg(p.pid, signal.SIGKILL)
    except ProcessLookupError:
        pass


def run_one(argv, d, case, mem_bytes, timeout) -> Proc:
    mode = case.mode
    stdin = subprocess.PIPE if case.stdin is not None else subprocess.DEVNULL
    kw = dict(cwd=d, stdin=stdin, start_new_session=True)
    if mode == "closed-stdout":
        p = subprocess.Popen(argv, stdout=None, stderr=subprocess.PIPE, preexec_fn=_limits(mem_bytes, 1), **kw)
    elif mode == "closed-stderr":
        p = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=None, preexec_fn=_limits(mem_bytes, 2), **kw)
    elif mode == "stdout-devfull":
        with open("/dev/full", "w") as full:
            p = subprocess.Popen(argv, stdout=full, stderr=subprocess.PIPE, preexec_fn=_limits(mem_bytes), **kw)
    else:
        p = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, preexec_fn=_limits(mem_bytes), **kw)
    note = ""
    if case.stdin is not None:
        try:
            p.stdin.write(case.stdin)
            p.stdin.close()
        except BrokenPipeError:
            pass
        p.stdin = None
    if mode == "head1":
        first = p.stdout.readline()
        p.stdout.close()
        p.stdout = None
    elif mode.startswith(("sigint:", "sigterm:")):
        delay = float(mode.split(":")[1])
        t_end = time.monotonic() + delay
        while time.monotonic() < t_end and p.poll() is None:
            time.sleep(0.01)
        if p.poll() is None:
            os.killpg(p.pid, signal.SIGINT if mode.startswith("sigint") else signal.SIGTERM)
        else:
            note = "finished before the signal"
    try:
        out, err = p.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        _kill(p)
        out, err = p.communicate()
        return Proc(p.returncode, (out or b"").decode(errors="replace"), (err or b"").decode(errors="replace"),
                    True, note)
    if mode == "head1":
        out = first
    return Proc(p.returncode, (out or b"").decode(errors="replace"), (err or b"").decode(errors="replace"),
                False, note)


# ---- meaning checks on success --------------------------------------------------------------------------

def _validates(d, name):
    r = subprocess.run(LINMOTOR + ["validate", name], cwd=d, capture_output=True, text=True)
    return None if r.returncode == 0 else f"{name} does not validate: {r.stderr.strip()[:200]}"


def _flagged(d, name, err):
    """A log of a loop that did not follow the excitation says so, in the file and on stderr."""
    text = (d / name).read_text() if (d / name).is_file() else ""
    ok = any(l.startswith("# warning:") for l in text.splitlines()) and "warning" in err
    return None if ok else f"{name} written without a '# warning:' line for a loop that did not follow"


def _float32_json(d, out):
    p = d / "o.json"
    if not p.exists():
        return None   # no gcc: exit 1 checked elsewhere
    recs = json.loads(p.read_text())
    if not all(r.get("backend") == "c-float32" and "float32_change" in r for r in recs):
        return "records lack backend c-float32 / float32_change"
    return None


def _out_complete(d, out):
    o = d / "o"
    if not (o / "metrics.json").is_file() or not (o / "report.html").is_file():
        return "o/ lacks metrics.json or report.html"
    return None


def _json_list(d, out):
    try:
        recs = json.loads((d / "o.json").read_text())
    except (OSError, ValueError) as e:
        return f"o.json unreadable: {e}"
    return None if isinstance(recs, list) and recs else "o.json is not a list of records"


def _unstable_measure(d, out, err=""):
    if "False" in out and re.search(r"measured_L_max_abs_db\s*\n?.*\d", out) and "unstable" not in (out + err).lower():
        return "a measured margin printed for an unstable loop without a word"
    return None


def _no_cogging(d, out, err=""):
    if "pitch" in out and "warning" not in err:
        return "a pitch reported for a flat map without a warning"
    return None


CHECKS = {"float32_json": _float32_json, "out_complete": _out_complete, "json_list": _json_list,
          "unstable_measure": _unstable_measure, "no_cogging_claimed": _no_cogging}


def _nonfinite_outputs(d: Path, before: dict, out: str) -> list[str]:
    found = []
    if NONFINITE.search(out):
        found.append("stdout: " + NONFINITE.search(out).group(0))
    for root, _, files in os.walk(d):
        for name in files:
            p = Path(root) / name
            rel = str(p.relative_to(d))
            if p.suffix not in (".json", ".csv", ".toml", ".txt") or p.is_symlink():
                continue
            if rel in before and before[rel][0] == "file" and before[rel][2] == hashlib.sha256(p.read_bytes()).hexdigest():
                continue
            if p.stat().st_size > 20_000_000:
                continue
            text = p.read_text(errors="replace")
            text = "\n".join(l for l in text.splitlines() if not l.startswith("#"))
            m = NONFINITE.search(text)
            if m:
                found.append(f"{rel}: {m.group(0)}")
    return found


# ---- classification ---------------------------------------------------------------------------------------

def classify(case, procs, before, after, d) -> tuple[set, list[str]]:
    hit, why = set(), []
    expected = set().union(*(CODES[e] for e in case.expect.split("|")))
    if case.mode == "head1":
        expected |= {0, 1, -signal.SIGPIPE}
    for p in procs:
        if p.note:
            why.append(p.note)
            return {"inconclusive"}, why
        text = p.out + p.err
        if "Traceback" in text or "unexpected error" in text:
            hit.add("traceback")
            why.append("traceback: " + _first(p.err, "Traceback", "unexpected error"))
        if p.timed_out:
            hit.add("unbounded")
            why.append("time limit hit")
            continue
        if (p.rc not in (0, 2) and MEMORY.search(p.err)) or p.rc in (-signal.SIGKILL, -signal.SIGSEGV):
            hit.add("unbounded")
            why.append(f"memory cap or crash (rc {p.rc}): {p.err.strip()[-200:]}")
        if p.rc not in expected:
            hit.add("wrong_exit")
            why.append(f"exit {p.rc}, expected {sorted(expected)}")
        if case.mode != "closed-stderr":
            lines = [l for l in p.err.splitlines() if l.strip()]
            errors = [l for l in lines if l.startswith("linmotor: error:")]
            foreign = [l for l in lines if not l.startswith("linmotor:")]
            if p.rc == 0:  # a table on stderr (--json -) is linmotor's; a library's warning is not
                foreign = [l for l in foreign if LIBRARY.search(l)]
            if foreign and "traceback" not in hit:
                hit.add("poor_message")
                why.append("foreign stderr: " + foreign[0][:160])
            if p.rc not in (0,) and not p.timed_out:
                if case.mode.startswith(("sig",)) and p.rc in (130, 143):
                    if len(lines) > 1:
                        hit.add("poor_message")
                        why.append(f"{len(lines)} stderr lines on interrupt")
                elif p.rc != -signal.SIGPIPE:
                    if len(errors) != 1:
                        hit.add("poor_message")
                        why.append(f"{len(errors)} error lines")
                    elif case.names and not any(n.lower() in errors[0].lower() for n in case.names):
                        hit.add("poor_message")
                        why.append(f"names none of {case.names}: {errors[0][:200]}")
                    elif len(errors[0]) > 600:
                        hit.add("poor_message")
                        why.append(f"error line of {len(errors[0])} characters")
        if p.rc == 0 and case.mode not in ("head1",):
            bad = _nonfinite_outputs(d, before, p.out)
            if bad:
                hit.add("silent_nonsense")
                why.append("non-finite output: " + "; ".join(bad[:3]))
            if case.check:
                name, _, arg = case.check.partition(":")
                msg = _validates(d, arg) if name == "toml_validates" else _flagged(d, arg, p.err) if name == "flagged" else (
                    CHECKS[name](d, p.out, p.err) if name in ("unstable_measure", "no_cogging_claimed")
                    else CHECKS[name](d, p.out))
                if msg:
                    hit.add("silent_nonsense")
                    why.append(msg)
    if case.mode.startswith("sig") and any(p.rc in (130, 143) for p in procs):
        new = [rel for rel in after if rel not in before and "/" not in rel
               and (rel.startswith(".") or after[rel][0] == "dir")]  # a staging directory or temporary file
        if new:  # an interrupted command leaves the previous outputs, nothing half-written
            hit.add("data_loss")
            why.append("half-written output left after the interrupt: " + ", ".join(sorted(new)[:3]))
    gone = lost(before, after, case.may_write)
    if gone:
        hit.add("data_loss")
        why.append("; ".join(gone[:4]))
    return hit, why


def _first(text, *keys):
    for line in text.splitlines():
        if any(k in line for k in keys):
            return line.strip()[:200]
    return text.strip().splitlines()[-1][:200] if text.strip() else ""


def _unlock(d: Path):
    for root, dirs, files in os.walk(d):
        for name in dirs + files:
            p = os.path.join(root, name)
            if not os.path.islink(p):
                try:
                    os.chmod(p, 0o755)
                except OSError:
                    pass
    os.chmod(d, 0o755)


def run_case(case, fixtures, work, mem_bytes, http_port, scale):
    d = Path(tempfile.mkdtemp(prefix="case-", dir=work))
    try:
        setup_case(case, d, fixtures)
        fields = {k: v for k, v in FIXTURES.items()}
        fields["HTTP"] = str(http_port)
        argv = (SCRIPT if case.script else LINMOTOR) + [a.format(**fields) for a in shlex.split(case.cmd)]
        before = snapshot(d)
        t0 = time.monotonic()
        timeout = case.timeout * scale
        if case.mode == "twice":
            with ThreadPoolExecutor(2) as ex:
                procs = list(ex.map(lambda _: run_one(argv, d, case, mem_bytes, timeout), range(2)))
        else:
            procs = [run_one(argv, d, case, mem_bytes, timeout)]
        wall = time.monotonic() - t0
        after = snapshot(d)
        hit, why = classify(case, procs, before, after, d)
        return {"name": case.name, "cmd": case.cmd, "classes": sorted(hit), "why": why,
                "rc": [p.rc for p in procs], "stderr": procs[0].err.strip().splitlines()[-1:] if procs[0].err.strip() else [],
                "wall_s": round(wall, 2)}
    finally:
        _unlock(d)
        shutil.rmtree(d, ignore_errors=True)


class _Quiet(http.server.SimpleHTTPRequestHandler):
    def log_message(self, *a):
        pass


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("-k", default="", help="run only the cases whose name contains this")
    ap.add_argument("-j", "--jobs", type=int, default=1, help="cases at a time (default 1)")
    ap.add_argument("--mem-gb", type=float, default=4.0, help="address-space cap per process [GB] (default 4)")
    ap.add_argument("--timeout-scale", type=float, default=1.0, help="multiply every case's time limit")
    ap.add_argument("--report", help="write every case's outcome as JSON")
    ap.add_argument("--list", action="store_true", help="list the cases and exit")
    ap.add_argument("--shard", default="1/1", help="I/N: run every N-th case from the I-th (default 1/1: all)")
    ap.add_argument("--fixtures", help="make the fixtures in this directory once and reuse them on later runs")
    args = ap.parse_args(argv)
    i, n = (int(v) for v in args.shard.split("/"))
    cases = [c for c in CASES if args.k in c.name][i - 1::n]
    if args.list:
        for c in cases:
            print(f"{c.name:50s} {c.expect:12s} linmotor {c.cmd}")
        print(f"{len(cases)} cases")
        return 0
    root = os.geteuid() == 0
    work = Path(tempfile.mkdtemp(prefix="linmotor-hostile-"))
    SCRIPT[:] = console_script(work)
    fixtures = Path(args.fixtures).resolve() if args.fixtures else work / "fixtures"
    if not (fixtures / ".extra" / "sweep.sqlite").is_file():
        shutil.rmtree(fixtures, ignore_errors=True)
        fixtures.mkdir(parents=True)
        print(f"making fixtures in {fixtures} ...", flush=True)
        make_fixtures(fixtures)
    server = socketserver.TCPServer(("127.0.0.1", 0), _Quiet)
    threading.Thread(target=server.serve_forever, daemon=True).start()
    http_port = server.server_address[1]
    mem = int(args.mem_gb * 2**30)
    results = []
    t0 = time.monotonic()

    def one(c):
        if root and "root-skips" in c.tags:
            return {"name": c.name, "cmd": c.cmd, "classes": ["skipped"], "why": ["permissions do not bind root"],
                    "rc": [], "stderr": [], "wall_s": 0}
        try:
            r = run_case(c, fixtures, work, mem, http_port, args.timeout_scale)
        except Exception as exc:  # noqa: BLE001 - a fault of the harness, not of the command: say so, go on
            r = {"name": c.name, "cmd": c.cmd, "classes": ["harness_error"], "why": [f"{type(exc).__name__}: {exc}"],
                 "rc": [], "stderr": [], "wall_s": 0}
        mark = "ok " if not set(r["classes"]) & set(CLASSES) else "BAD"
        print(f"{mark} {c.name:48s} rc={r['rc']} {r['wall_s']:6.1f}s {' '.join(r['classes'])} "
              f"{' | '.join(r['why'])[:300]}", flush=True)
        return r

    with ThreadPoolExecutor(max(1, args.jobs)) as ex:
        results = list(ex.map(one, cases))
    server.shutdown()
    shutil.rmtree(work, ignore_errors=True)
    counts = {k: sum(k in r["classes"] for r in results) for k in CLASSES}
    broken = sum(bool(set(r["classes"]) & set(CLASSES)) for r in results)
    other = {k: sum(k in r["classes"] for r in results) for k in ("inconclusive", "skipped", "harness_error")}
    print(f"\n{len(results)} cases in {time.monotonic() - t0:.0f} s: {len(results) - broken} kept every promise, "
          f"{broken} broke one or more")
    for k in CLASSES:
        print(f"  {k:16s} {counts[k]}")
    for k, v in other.items():
        if v:
            print(f"  ({k}: {v})")
    if args.report:
        Path(args.report).write_text(json.dumps({"counts": counts, "cases": results}, indent=1))
    return 1 if broken else 0


if __name__ == "__main__":
    sys.exit(main())
