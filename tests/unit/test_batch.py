"""The runs of a batch (a sweep's worker) share what equal inputs give (linmotor.shared), and
nothing else: every row, every metric and every 'auto' substep choice is the one the run makes
alone, bit for bit."""

from __future__ import annotations

import numpy as np
import pytest

from linmotor import metrics, scenarios, shared, sweeps
from linmotor.sim import engine
from linmotor.sweeps import runner

#: fields that differ between two runs of the same case (times, the process)
VOLATILE = {"sim_wall_s"}


def _sweep(samples=3, duration=0.3, controllers=("PID", "DCARC1")):
    return sweeps.Sweep(base="dcarc-case1-set1", controllers=list(controllers), design="random", samples=samples,
                        seed=3, set={"duration": duration},
                        vary=[{"path": "plant.motor.payload", "uniform": [0.0, 10.0]}])


def _record(row):
    return {k: v for k, v in row["record"].items() if k not in VOLATILE}


@pytest.mark.slow
def test_rows_with_the_memo_equal_rows_without_it():
    """Every (case, controller) run through one process's memo, twice over, against each run alone
    (a memo that keeps nothing): the same records, bit for bit; the second pass shares the reference
    rows and each run's own substep choice."""
    sw = _sweep(samples=2)
    todo = runner.tasks(sw, set())
    alone = []
    for t in todo:
        with shared.using(shared.Memo(0)):  # keeps nothing: every value computed for its run
            alone.append(runner._execute(t))
    memo = shared.Memo(64)
    with shared.using(memo):
        first = [runner._execute(t) for t in todo]
        hits = memo.hits
        second = [runner._execute(t) for t in todo]
    assert all(r["status"] == "ok" for r in alone + first + second)
    assert [_record(r) for r in first] == [_record(r) for r in alone]
    assert [_record(r) for r in second] == [_record(r) for r in alone]
    assert all(r["choice_shared"] for r in second) and not any(r["choice_shared"] for r in first)
    assert memo.hits > hits
    for r in first:  # the parts' times are the run's own and add up
        assert r["compiled_s"] == pytest.approx(r["loop_s"] + r["pilot_loop_s"] + r["estimate_s"])
        assert 0 < r["compiled_s"] <= r["wall_s"] and 0 < r["compiled_cpu_s"] <= r["cpu_s"] + 1e-3


def test_a_choice_is_shared_only_between_equal_runs():
    """Two payloads: two pilot runs, each choice the one made outside any memo; the first case again
    with what the pilot does not read changed (the description) shares the first one's choice."""
    a = scenarios.load("dcarc-case1-set1", {"duration": 0.3, "plant.motor.payload": 0.0}, controllers=["PID"])
    b = scenarios.load("dcarc-case1-set1", {"duration": 0.3, "plant.motor.payload": 9.0}, controllers=["PID"])
    alone = [s.prepare("PID").substeps_auto for s in (a, b)]
    memo = shared.Memo()
    with shared.using(memo):
        pa, pb = a.prepare("PID"), b.prepare("PID")
        again = scenarios.load("dcarc-case1-set1", {"duration": 0.3, "plant.motor.payload": 0.0,
                                                    "description": "the same stage"},
                               controllers=["PID"]).prepare("PID")
    assert [pa.substeps_auto, pb.substeps_auto] == alone
    assert not pa.timing["shared"] and not pb.timing["shared"] and again.timing["shared"]
    assert again.substeps_auto is pa.substeps_auto
    assert again.timing["pilot_loop_s"] == 0.0 and again.timing["estimate_s"] == 0.0


def test_shared_arrays_are_each_runs_own():
    """The reference rows handed out from the memo are equal to the rows computed alone, and a run
    writing to its copy changes no other run's."""
    s = scenarios.load("demo", {"duration": 0.1, "sim.substeps": 2})
    c = s.controllers[0]
    alone = engine.prepare(s.stage, c, s.reference, s.duration, s.options).ref
    with shared.using(shared.Memo()):
        p1 = engine.prepare(s.stage, c, s.reference, s.duration, s.options)
        p1.ref[:] = np.nan
        p2 = engine.prepare(s.stage, c, s.reference, s.duration, s.options)
    assert np.array_equal(p2.ref, alone) and p2.ref is not p1.ref


def test_an_unhashable_key_is_computed_not_shared():
    memo = shared.Memo()
    calls = []
    with shared.using(memo):
        for _ in range(2):
            shared.get("x", ([1, 2],), lambda: calls.append(1))
            shared.get("y", (1, 2), lambda: calls.append(2))
    assert calls == [1, 2, 1] and memo.hits == 1


def test_the_memo_keeps_the_most_recent_entries():
    memo = shared.Memo(2)
    with shared.using(memo):
        for k in (1, 2, 1, 3):
            shared.get("k", (k,), lambda: k)
    assert list(memo.values) == [("k", 1), ("k", 3)]


def test_metrics_by_slices_equal_metrics_by_masks():
    """summary reads contiguous selections as slices: the same numbers as the boolean masks of
    the per-period and final-window functions."""
    s = scenarios.load("dcarc-case1-set1", {"duration": 2.6, "sim.substeps": 2}, controllers=["DCARC1"])
    r = s.run("DCARC1")
    with shared.using(shared.Memo()):
        m = metrics.summary(r)
        m2 = metrics.summary(r)  # the selections from the memo
    assert m == m2
    assert m["e_max_per_period_um"] == [x * 1e6 for x in metrics.per_period_max(r.t, r.e, r.period, r.duration)]
    assert m["e_meas_rms_per_period_um"] == [x * 1e6 for x in metrics.per_period_rms(r.t, r.e_meas, r.period,
                                                                                    r.duration)]
    f0, f1 = r.final_window
    mask = (r.t >= f0 - 1e-12) & (r.t <= f1 + 1e-12)
    assert m["e_rms_final_um"] == metrics.l2(r.e[mask]) * 1e6 and m["e_final_um"] == metrics.e_max(r.e[mask]) * 1e6


def test_signals_left_as_views_hold_the_same_values():
    s = scenarios.load("demo", {"duration": 0.1, "sim.substeps": 2})
    name = s.controllers[0].name
    a, b = s.run(name), s.run(name, copy_signals=False)
    assert a.signals.keys() == b.signals.keys()
    assert all(np.array_equal(a.signals[k], b.signals[k]) for k in a.signals)
    assert all(a.signals[k].flags.c_contiguous for k in a.signals)


@pytest.mark.parametrize("n, workers", [(0, 2), (1, 2), (7, 2), (48, 2), (1000, 2), (1000, 1), (5, 16)])
def test_chunks_cover_every_run_once_in_order(n, workers):
    todo = list(range(n))
    parts = runner.chunks(todo, workers)
    assert [x for c in parts for x in c] == todo
    assert all(1 <= len(c) <= runner.CHUNK_MAX for c in parts)
    if n >= runner.CHUNK_MAX * runner.CHUNKS_PER_WORKER * workers:
        assert len(parts) >= runner.CHUNKS_PER_WORKER * workers


def test_execute_many_is_execute_of_each():
    sw = _sweep(samples=2, duration=0.1, controllers=("PID",))
    todo = runner.tasks(sw, set())
    assert [_record(r) for r in runner.execute_many(todo)] == [_record(runner.execute(t)) for t in todo]
