"""Running a sweep: (case, controller) runs mapped through an executor into the store.

Executors:

* a local process pool (:class:`concurrent.futures.ProcessPoolExecutor`, ``spawn`` start
  method); each worker's initializer imports linmotor and runs every controller of the
  sweep for a few samples, so the compiled code (numba) is loaded once per worker and
  every case after that costs its simulation only;
* a ``dask.distributed`` cluster: a scheduler address, or ``local`` for a LocalCluster on
  this machine (loopback only). Each worker is warmed the same way (``Client.run``).

Both call the same :func:`execute` on the same task dicts, so a case gives the same row,
bit for bit, wherever it runs (in this process too: ``inline``, the papers' studies' short
runs). A task of a pool or a cluster is a chunk of consecutive runs (:func:`chunks`), and its
rows come back as they are committed: the fields of the store and the times of the run's
parts, never the run's arrays. The parent process commits each row to the store as it
arrives, so nothing is lost or run twice when the sweep is killed and rerun (the runs of a
chunk that had not come back run again).

A worker process keeps what its runs share (:data:`MEMO`, :mod:`linmotor.shared`): the
reference's rows and its check, the ``'auto'`` substep choice of equal (stage, controller,
reference, options), the metrics' masks; so a case costs its compiled loop, its substep
choice when that is its own, and a few milliseconds of Python (building the case's scenario,
its arrays, its metrics: docs/timing.md measures them).
"""

from __future__ import annotations

import atexit
import hashlib
import os
import shutil
import socket
import tempfile
import time
from contextlib import contextmanager
from dataclasses import dataclass

from .. import shared
from . import SweepError

DASK_CONNECT_TIMEOUT_S = 4.0
"""A scheduler that does not answer within this time is an error (exit 2)."""

WARM_DURATION_SAMPLES = 20

_BASE_FILES: dict = {}


class SweepAborted(RuntimeError):
    """The executor broke (e.g. a worker process was killed); committed rows are kept."""


def base_file(text: str) -> str:
    """The base scenario's text as a file in this worker process (written once per process)."""
    key = hashlib.sha256(text.encode()).hexdigest()
    path = _BASE_FILES.get(key)
    if path is None:
        d = tempfile.mkdtemp(prefix="linmotor-sweep-")
        atexit.register(shutil.rmtree, d, True)
        path = os.path.join(d, "base.toml")
        with open(path, "w", encoding="utf-8") as f:
            f.write(text)
        _BASE_FILES[key] = path
    return path


def worker_name() -> str:
    return f"{socket.gethostname()}:{os.getpid()}"


def warm(base_text: str, overrides: dict, controllers: tuple, plugin_dir: str | None = None) -> str:
    """Load the compiled code in this process: every controller for a few samples."""
    from .. import scenarios
    from ..sim.engine import SimulationDiverged

    try:
        s = scenarios.load(base_file(base_text), overrides, plugin_dir)
        for c in controllers:
            try:
                s.run(c, duration=WARM_DURATION_SAMPLES * s.options.Ts)
            except SimulationDiverged:
                pass
    except Exception:  # noqa: BLE001 - the runs themselves report any error
        pass
    return worker_name()


def _exit_with_parent(parent: int, period_s: float = 0.5) -> None:
    """A daemon thread that ends this worker process when its parent is gone (killed): an
    orphaned worker would otherwise go on computing runs whose results nobody commits."""
    import threading

    def watch():
        while True:
            time.sleep(period_s)
            if os.getppid() != parent:
                os._exit(1)

    threading.Thread(target=watch, name="linmotor-parent-watch", daemon=True).start()


def pool_init(base_text: str, overrides: dict, controllers: tuple, parent: int, plugin_dir: str | None = None) -> None:
    """Initializer of a local pool's worker: the parent watch, then the warm-up.

    ``parent`` is the pid of the process that made the pool (a worker whose parent died
    while it was still starting has already been adopted by another process)."""
    import signal

    if os.getppid() != parent:
        os._exit(1)
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the parent's to handle (it stops the pool)
    _exit_with_parent(parent)
    warm(base_text, overrides, controllers, plugin_dir)


@contextmanager
def single_threaded_children():
    """Worker processes started inside inherit one-thread BLAS settings (read at their import)."""
    old = {k: os.environ.get(k) for k in SINGLE_THREAD_ENV}
    os.environ.update(SINGLE_THREAD_ENV)
    try:
        yield
    finally:
        for k, v in old.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


#: each worker runs one single-threaded case at a time: BLAS threads would only compete
#: for the cores (and OpenBLAS's spin-waiting threads take CPU time from the other workers)
SINGLE_THREAD_ENV = {"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}


#: what the runs of this process share (reference rows, substep choices, metric masks: see
#: :mod:`linmotor.shared`), kept from one task to the next
MEMO = shared.Memo(32)

#: the fields of a row that time its parts in the worker [s] (not stored: the store keeps wall_s, loop_s)
TIMES = ("loop_s", "loop_cpu_s", "choose_s", "choose_cpu_s", "pilot_loop_s", "estimate_s", "compiled_s", "cpu_s",
         "compiled_cpu_s")


def execute(task: dict) -> dict:
    """One (case, controller) run: a store row. Never raises: a failure is a row.

    Besides the store's columns the row has the times of :data:`TIMES`: ``loop_s`` the run's
    compiled loop, ``choose_s`` choosing its ``'auto'`` substeps (of it ``pilot_loop_s``, the pilot
    run's compiled loop, and ``estimate_s``, the step-doubling estimate: 0 when the choice was
    shared with an earlier run of this process, ``choice_shared``; ``substeps`` the count the run
    used), ``compiled_s`` the sum of the compiled parts (loop, pilot loop, estimate); ``wall_s``
    less ``compiled_s`` is the Python work of the run in this process. ``cpu_s``,
    ``compiled_cpu_s``, ``loop_cpu_s`` and ``choose_cpu_s`` are the same as CPU time of this
    thread (what a loaded machine does not inflate)."""
    with shared.using(MEMO):
        return _execute(task)


def execute_many(tasks: list) -> list:
    """:func:`execute` of each task, in order (one task of a pool or a cluster: a chunk of runs)."""
    return [execute(t) for t in tasks]


def _execute(task: dict) -> dict:
    from .. import scenarios
    from ..report.records import record
    from ..sim.engine import SimulationDiverged

    t0, c0 = time.perf_counter(), time.thread_time()
    row = {k: task[k] for k in ("scenario_hash", "controller", "sweep", "case_index", "params")}
    rec, loop, timing, substeps = None, None, {}, None
    try:
        s = scenarios.load(base_file(task["base_text"]), task["overrides"], task.get("plugin_dir"),
                           controllers=[task["controller"]])
        prep = s.prepare(task["controller"])
        timing, substeps = prep.timing, int(prep.options.substeps)
        try:
            res = s.run_prepared(prep, copy_signals=False)
            status, message = "ok", None
        except SimulationDiverged as exc:
            res, status, message = exc.result, "diverged", str(exc)
        rec = record(res, s.name)
        rec["status"] = "ok" if status == "ok" else message
        loop = float(res.info.sim_wall_s)
    except Exception as exc:  # noqa: BLE001 - recorded, the sweep goes on
        status, message = "failed", f"{type(exc).__name__}: {' '.join(str(exc).split())}"

    def get(key):
        return float(timing.get(key, 0.0))

    pilot, est = get("pilot_loop_s"), get("estimate_s")
    row.update(status=status, message=message, record=rec, loop_s=loop, loop_cpu_s=get("loop_cpu_s"),
               choose_s=get("choose_s"), choose_cpu_s=get("choose_cpu_s"), choice_shared=bool(timing.get("shared")),
               pilot_loop_s=pilot, estimate_s=est, compiled_s=(loop or 0.0) + pilot + est,
               compiled_cpu_s=get("loop_cpu_s") + get("pilot_loop_cpu_s") + get("estimate_cpu_s"),
               substeps=substeps, cpu_s=time.thread_time() - c0, wall_s=time.perf_counter() - t0, worker=worker_name())
    return row


#: the most runs in one task of a pool or a cluster
CHUNK_MAX = 8
#: tasks per worker at least (when there are runs enough): the last ones finish close together
CHUNKS_PER_WORKER = 8


def chunks(todo: list, workers: int) -> list:
    """The runs in consecutive chunks of at most :data:`CHUNK_MAX`, at least
    :data:`CHUNKS_PER_WORKER` chunks per worker when there are runs enough: one task (its
    transport, its scheduling) serves several runs, and the workers still end within about one
    chunk of each other."""
    size = max(1, min(CHUNK_MAX, len(todo) // (CHUNKS_PER_WORKER * max(1, workers))))
    return [todo[i:i + size] for i in range(0, len(todo), size)]


def _failed_rows(chunk: list, exc: BaseException) -> list:
    rows = []
    for t in chunk:
        row = {k: t[k] for k in ("scenario_hash", "controller", "sweep", "case_index", "params")}
        row.update(status="failed", message=f"{type(exc).__name__}: {exc}", record=None)
        rows.append(row)
    return rows


def tasks(sweep, done: set) -> list:
    """Task dicts of the runs not yet in the store (each scenario-controller pair once)."""
    out, seen = [], set(done)
    for case, ctrl in sweep.runs():
        key = (case.scenario_hash, ctrl)
        if key in seen:
            continue
        seen.add(key)
        out.append({"scenario_hash": case.scenario_hash, "controller": ctrl, "sweep": sweep.name,
                    "case_index": case.index, "params": case.params, "overrides": case.overrides,
                    "base_text": sweep.base_text, "plugin_dir": sweep.plugin_dir})
    return out


@dataclass
class Outcome:
    total: int          # distinct runs of the sweep
    skipped: int        # already in the store
    ran: int            # run and committed now
    failed: int         # of those, status failed or diverged
    wall_s: float
    workers: int
    executor: str


def default_workers() -> int:
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not Linux
        return max(1, os.cpu_count() or 1)


def _pool(workers: int, sweep):
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    return ProcessPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context("spawn"),
                               initializer=pool_init,
                               initargs=(sweep.base_text, sweep.fixed, sweep.controllers, os.getpid(), sweep.plugin_dir))


def check_dask_address(address: str) -> str:
    """``local`` or a scheduler address (tcp://host:port, host:port, tls://...)."""
    if address == "local":
        return address
    addr = address if "://" in address else f"tcp://{address}"
    scheme, _, rest = addr.partition("://")
    host, _, port = rest.rpartition(":")
    if scheme not in ("tcp", "tls", "inproc", "ucx", "ws", "wss") or not host or not port.isdigit():
        raise SweepError(f"--dask {address!r} is invalid: accepted is local or a scheduler address "
                         "host:port (e.g. tcp://10.0.0.5:8786)")
    return addr


def _not_a_scheduler(addr: str, wait: float) -> str | None:
    """Why the server at a tcp address is not a Dask scheduler, or None when it may be one.

    A scheduler greets a new connection first, with its handshake in Dask's TCP framing: the
    number of frames and each frame's length as little-endian 64-bit integers, then the frames (a
    few hundred bytes). A server that says nothing within ``wait`` seconds (an HTTP server waits
    for a request), or whose first bytes announce an absurd frame, is something else; nothing is
    sent to it."""
    import socket
    import struct

    scheme, _, rest = addr.partition("://")
    host, _, port = rest.rpartition(":")
    if scheme != "tcp":
        return None
    try:
        s = socket.create_connection((host.strip("[]"), int(port)), timeout=wait)
    except (OSError, ValueError):
        return None  # nothing listens: the client's own error says so
    with s:
        head = b""
        try:
            while len(head) < 16:
                chunk = s.recv(16 - len(head))
                if not chunk:
                    break
                head += chunk
        except OSError:  # the wait is over
            pass
    if not head:
        return f"the server sent nothing in {wait:g} s (a Dask scheduler greets a new connection at once)"
    if head[:1].isalpha() or len(head) < 16:
        return f"the server replied {head.decode('ascii', 'replace')!r}, which is not Dask's framing"
    n, first = struct.unpack("<QQ", head)
    if not 1 <= n <= 64 or first > 64 * 1024**2:
        return (f"the server announced {n} frames, the first of {first} bytes (a Dask handshake is a few frames "
                "of a few hundred bytes)")
    return None


class DaskSession:
    """A dask.distributed Client (and its LocalCluster for ``local``), closed on exit."""

    def __init__(self, address: str, workers: int | None):
        import logging

        from distributed import Client, LocalCluster

        self.cluster = None
        addr = check_dask_address(address)
        if addr == "local":
            self.cluster = LocalCluster(n_workers=workers or default_workers(), threads_per_worker=1,
                                        processes=True, host="127.0.0.1", dashboard_address=None,
                                        silence_logs=logging.ERROR)
            self.client = Client(self.cluster)
        else:
            t0 = time.monotonic()
            why = _not_a_scheduler(addr, DASK_CONNECT_TIMEOUT_S / 2)
            if why:
                raise SweepError(f"--dask {address}: not a Dask scheduler: {why}; accepted is the address of a "
                                 "running scheduler (dask scheduler) or local")
            try:
                self.client = Client(addr, timeout=f"{DASK_CONNECT_TIMEOUT_S}s")
            except (OSError, TimeoutError) as exc:
                raise SweepError(f"--dask {address}: no Dask scheduler answered within "
                                 f"{DASK_CONNECT_TIMEOUT_S:g} s ({type(exc).__name__}); accepted is the "
                                 "address of a running scheduler (dask scheduler) or local") from None
            except (MemoryError, Exception) as exc:  # noqa: BLE001 - another protocol's bytes read as Dask frames
                raise SweepError(f"--dask {address}: not a Dask scheduler: its reply could not be read as Dask's "
                                 f"protocol ({type(exc).__name__}); accepted is the address of a running scheduler "
                                 "(dask scheduler) or local") from None
            try:
                self.client.wait_for_workers(1, timeout=max(1.0, DASK_CONNECT_TIMEOUT_S - (time.monotonic() - t0)))
            except (OSError, TimeoutError):
                self.close()
                raise SweepError(f"--dask {address}: the scheduler answered but has no workers (start "
                                 f"some with dask worker {addr})") from None
        self.address = addr

    @property
    def n_workers(self) -> int:
        return len(self.client.scheduler_info().get("workers", {}))

    def close(self):
        try:
            self.client.close()
        finally:
            if self.cluster is not None:
                self.cluster.close()


def run(sweep, store, *, workers: int | None = None, dask=None, progress=None, inline: bool = False) -> Outcome:
    """Run every (case, controller) of ``sweep`` not yet in ``store``; commit each as it finishes.

    ``dask``: None (local process pool), a scheduler address, ``"local"``, or an open
    :class:`DaskSession` (closed when the run ends). ``inline``: in this process, one run
    after the other (small sweeps, where starting worker processes would cost more).
    ``progress(row)`` is called after each commit. Raises :class:`SweepAborted` if the
    executor breaks; the rows committed until then stay in the store.
    """
    t0 = time.perf_counter()
    done = store.done()
    todo = tasks(sweep, done)
    total = len({(c.scenario_hash, k) for c, k in sweep.runs()})
    out = Outcome(total=total, skipped=total - len(todo), ran=0, failed=0, wall_s=0.0,
                  workers=0, executor="dask" if dask else "pool")

    def commit(row):
        if store.add(row):
            out.ran += 1
            out.failed += row["status"] != "ok"
        if progress is not None:
            progress(row)

    if not todo:
        out.wall_s = time.perf_counter() - t0
        return out
    if dask:
        session = dask if isinstance(dask, DaskSession) else DaskSession(dask, workers)
        try:
            from distributed import as_completed

            session.client.run(warm, sweep.base_text, sweep.fixed, sweep.controllers, sweep.plugin_dir)
            out.workers = session.n_workers
            parts = chunks(todo, out.workers)
            futs = [session.client.submit(execute_many, c, pure=False,
                                          key=f"linmotor-{c[0]['scenario_hash']}-{c[0]['controller']}-{len(c)}")
                    for c in parts]
            by_key = {f.key: c for f, c in zip(futs, parts)}
            for fut in as_completed(futs):
                try:
                    rows = fut.result()
                except Exception as exc:  # noqa: BLE001 - e.g. KilledWorker: recorded as failed
                    rows = _failed_rows(by_key[fut.key], exc)
                for row in rows:
                    commit(row)
        finally:
            session.close()
    elif inline:
        out.workers, out.executor = 1, "inline"
        for t in todo:
            commit(execute(t))  # each committed at once: there is no transport to save
    else:
        from concurrent.futures import as_completed
        from concurrent.futures.process import BrokenProcessPool

        n = max(1, min(workers or default_workers(), len(todo)))
        out.workers = n
        pool = _pool(n, sweep)
        try:
            with single_threaded_children():  # the pool starts its processes as tasks arrive
                futs = [pool.submit(execute_many, c) for c in chunks(todo, n)]
            for fut in as_completed(futs):
                try:
                    rows = fut.result()
                except BrokenProcessPool as exc:
                    raise SweepAborted(f"a worker process died ({exc}); {store.count()} runs are in the store; "
                                       "rerun the same command to resume (from a Python script: the workers "
                                       "re-import it, so run the sweep under `if __name__ == \"__main__\":`; "
                                       "a script without that guard makes every worker die at start)") from None
                for row in rows:
                    commit(row)
        except BaseException:
            pool.shutdown(wait=False, cancel_futures=True)
            raise
        pool.shutdown(wait=True)
    out.wall_s = time.perf_counter() - t0
    return out


def records(sweep, store) -> list:
    """One record per (case, controller) of the sweep, from the store (finished runs only).

    Fields: ``case``, the varied values under their key paths, the fields of ``run --json``
    (scenario, controller, metrics, status), then scenario_hash, wall_s, worker.
    """
    rows = store.rows()
    out = []
    for case, ctrl in sweep.runs():
        r = rows.get((case.scenario_hash, ctrl))
        if r is None:
            continue
        rec = {"case": case.index, **case.params}
        if r["record"] is not None:
            rec.update(r["record"])
        else:
            rec.update(scenario=case.scenario, controller=ctrl, status=r["message"] or r["status"])
        rec.update(scenario_hash=case.scenario_hash, wall_s=r["wall_s"], worker=r["worker"])
        out.append(rec)
    return out


def frame(sweep, store):
    """The sweep's records as a pandas DataFrame (lists as Python lists)."""
    import pandas as pd

    return pd.DataFrame(records(sweep, store))
