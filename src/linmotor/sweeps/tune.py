"""Gain tuning with Optuna: minimize a metric of one scenario (or of every case of a sweep:
robust tuning, mean or worst case) over some controller parameters, under constraints.

Each trial sets the parameters through the scenario's key paths
(``controllers[NAME].params.kp``) and runs the same :func:`linmotor.sweeps.runner.execute`
as a sweep, so a trial's runs are ordinary sweep runs. The study lives in Optuna's RDB
storage (an SQLite file): rerunning the same command continues it up to ``trials``
finished trials; trials that were running when a process was killed are marked failed.

Objective: ``e_meas_rms_um`` (L2[e] of the measured error y - y_d: what the machine itself can
evaluate, since a real stage has no true position) by default, or any scalar metric of
``run --json`` (e.g. ``e_rms_um`` for the true error, ``e_meas_max_um`` for e_M). Constraints
(the worst over the cases): ``saturated_fraction <= max_saturated`` (default 0: never saturate),
and optionally ``chattering <= max_chattering``, ``u_peak <= max_u``. A trial whose run diverges fails.
With ``limits`` (:class:`linmotor.sweeps.margins.Limits`) every trial is first analysed with the
loop model of ``linmotor analyze`` on every case: a trial whose loop is unstable or misses a margin
on any case is pruned before it is simulated (the starting gains are simulated unless unstable, for
the comparison, but cannot be the best when they miss a margin).
The first trial is the starting gains, so the comparison with them is always at hand.
The search space of a parameter is log-uniform over [start/10, 10 start] unless given.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
from dataclasses import dataclass, field

from . import SweepError

class NoFeasibleTrial(RuntimeError):
    """No finished trial met the constraints (a result, not bad input: exit code 1)."""


SPAN = 10.0  # default search range: start / SPAN .. start * SPAN (log-uniform)


@dataclass
class Problem:
    """What is tuned and how it is judged."""

    base_text: str                 # the scenario evaluated (TOML text)
    base_label: str
    controller: str
    params: tuple
    ranges: dict                   # param -> (low, high)
    cases: list                    # list of override dicts (one per case)
    start: dict                    # param -> starting value
    objective: str = "e_meas_rms_um"
    aggregate: str = "mean"        # mean | worst | p90 over the cases
    max_saturated: float = 0.0
    max_chattering: float | None = None
    max_u: float | None = None
    log: dict = field(default_factory=dict)
    plugin_dir: str | None = None  # where the base's ``plugins`` are found first
    limits: object = None          # margins.Limits: margin constraints on every case (None: no analysis)
    objectives: tuple = ()         # two or more metrics: a multi-objective study (Pareto front)

    @property
    def names(self) -> tuple:
        """The metrics minimized: ``objectives``, or ``(objective,)``."""
        return tuple(self.objectives) or (self.objective,)

    def key(self) -> str:
        """A study name that changes whenever the problem does."""
        d = {"base": self.base_text, "ctrl": self.controller, "params": self.params,
             "ranges": {k: list(v) for k, v in self.ranges.items()}, "cases": self.cases,
             "objective": self.objective, "aggregate": self.aggregate, "sat": self.max_saturated,
             "chat": self.max_chattering, "u": self.max_u}
        if self.objectives:
            d["objectives"] = list(self.objectives)
        if self.limits is not None:
            d["limits"] = [self.limits.min_phase_margin, self.limits.min_gain_margin, self.limits.max_sensitivity_db]
        h = hashlib.sha256(json.dumps(d, sort_keys=True, default=str).encode()).hexdigest()[:12]
        return f"linmotor-tune-{self.controller}-{h}"

    def tasks(self, values: dict) -> list:
        over = {f"controllers[{self.controller}].params.{p}": v for p, v in values.items()}
        return [{"scenario_hash": "", "controller": self.controller, "sweep": "tune", "case_index": i,
                 "params": dict(values), "overrides": {**case, **over}, "base_text": self.base_text,
                 "plugin_dir": self.plugin_dir}
                for i, case in enumerate(self.cases)]

    def judge(self, rows: list) -> dict:
        """Objective, constraint values (<= 0 is met) and aggregated metrics of one trial's runs."""
        bad = [r for r in rows if r["status"] != "ok"]
        if bad:
            return {"failed": bad[0]["message"] or bad[0]["status"]}
        recs = [r["record"] for r in rows]

        def agg(m, how):
            xs = [float(r[m]) for r in recs]
            if how == "p90":
                import numpy as np

                return float(np.percentile(xs, 90))
            return max(xs) if how == "worst" else sum(xs) / len(xs)

        metrics = {m: agg(m, self.aggregate) for m in ("e_rms_um", "e_max_um", "e_meas_rms_um", "e_meas_max_um",
                                                      "u_peak", "saturated_fraction", "chattering")}
        for m in self.names:
            metrics[m] = agg(m, self.aggregate)
        worst = {m: agg(m, "worst") for m in ("saturated_fraction", "chattering", "u_peak")}
        cons = {"saturated": worst["saturated_fraction"] - self.max_saturated}
        if self.max_chattering is not None:
            cons["chattering"] = worst["chattering"] - self.max_chattering
        if self.max_u is not None:
            cons["u_max"] = worst["u_peak"] - self.max_u
        return {"value": metrics[self.names[0]], "values": [metrics[m] for m in self.names],
                "constraints": cons, "metrics": metrics,
                "worst": worst}


def controller_fields(scenario, name: str) -> dict:
    """Numeric parameters of a scenario's controller and their values."""
    import dataclasses

    c = scenario.controller(name)
    if dataclasses.is_dataclass(c):
        items = {f.name: getattr(c, f.name) for f in dataclasses.fields(c)}
    else:
        items = dict(vars(c))
    return {k: v for k, v in items.items()
            if isinstance(v, (int, float)) and not isinstance(v, bool) and k != "name"}


def _constraints(trial):
    return list(trial.user_attrs.get("constraints", {"none": 1.0}).values())


def _feasible(trial) -> bool:
    return all(c <= 0 for c in trial.user_attrs.get("constraints", {"none": 1.0}).values())


class Evaluator:
    """Runs trials' tasks in this process (workers = 1) or on a process pool."""

    def __init__(self, problem: Problem, workers: int):
        self.workers = workers
        self.pool = None
        if workers > 1:
            import multiprocessing
            from concurrent.futures import ProcessPoolExecutor

            from .runner import pool_init

            self.pool = ProcessPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context("spawn"),
                                            initializer=pool_init,
                                            initargs=(problem.base_text, problem.cases[0], (problem.controller,),
                                                      os.getpid(), problem.plugin_dir))

    def map(self, tasks: list, fn=None) -> list:
        """``fn`` (default :func:`linmotor.sweeps.runner.execute`) of every task, in order."""
        from .runner import execute, single_threaded_children

        fn = execute if fn is None else fn
        if self.pool is None:
            return [fn(t) for t in tasks]
        with single_threaded_children():
            futs = [self.pool.submit(fn, t) for t in tasks]
        return [f.result() for f in futs]

    def close(self):
        if self.pool is not None:
            self.pool.shutdown(wait=True, cancel_futures=True)


@dataclass
class Outcome:
    best_params: dict
    best_value: float
    start_value: float | None
    trials: int
    feasible: int
    best_metrics: dict
    start_metrics: dict | None
    study_name: str
    pruned: int = 0                     # trials pruned by the margins before any simulation
    best_margins: dict | None = None    # worst-case margins over the cases (margins.summary)
    start_margins: dict | None = None
    margin_notes: tuple = ()            # e.g. the linear part a PADOB is constrained on
    pareto: list = field(default_factory=list)   # multi-objective: the feasible non-dominated trials
    start_values: list | None = None    # multi-objective: every objective at the start
    feasible_values: list = field(default_factory=list)   # the objectives of every feasible trial
    start_feasible: bool = False        # the start met every constraint (margins included)


def tune(problem: Problem, trials: int, storage: str | None = None, workers: int = 1, seed: int = 0,
         progress=None) -> Outcome:
    """Run (or continue) the study up to ``trials`` finished trials; the best feasible trial.

    Finished trials are those completed, pruned by the margins, or failed with a message."""
    import optuna
    from optuna.trial import TrialState

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    url = None
    if storage:
        url = f"sqlite:///{storage}"
    native = hasattr(optuna.trial.Trial, "set_constraint")  # Optuna >= 5; older ones take constraints_func
    sampler = optuna.samplers.TPESampler(seed=seed, n_startup_trials=max(4, min(10, trials // 4)),
                                         multivariate=True, **({} if native else {"constraints_func": _constraints}))
    try:
        study = optuna.create_study(directions=["minimize"] * len(problem.names), storage=url,
                                    study_name=problem.key(), load_if_exists=True, sampler=sampler)
    except Exception as exc:  # noqa: BLE001 - e.g. not an SQLite file, read-only
        raise SweepError(f"--storage {storage}: cannot be used as an Optuna study storage: "
                         f"{' '.join(str(exc).split())[:200]}") from None
    for t in study.get_trials(deepcopy=False, states=(TrialState.RUNNING,)):
        study.tell(t.number, state=TrialState.FAIL)  # killed mid-trial: failed without a message
    if not study.get_trials(deepcopy=False):
        study.enqueue_trial(dict(problem.start), user_attrs={"start": True})
    dist = {p: optuna.distributions.FloatDistribution(lo, hi, log=problem.log.get(p, True))
            for p, (lo, hi) in problem.ranges.items()}

    def finished():
        return [t for t in study.get_trials(deepcopy=False,
                                            states=(TrialState.COMPLETE, TrialState.PRUNED, TrialState.FAIL))
                if t.state != TrialState.FAIL or "message" in t.user_attrs]

    def constrain(tr, cons):
        tr.set_user_attr("constraints", cons)
        if native:
            for name, c in cons.items():
                tr.set_constraint(name, c)

    notes = set()
    ev = Evaluator(problem, workers)
    try:
        while len(finished()) < trials:
            n = min(max(1, workers), trials - len(finished()))
            batch = [study.ask(dist) for _ in range(n)]
            values = [{p: tr.params[p] for p in problem.params} for tr in batch]
            checks = _check_margins(problem, values, ev)
            notes.update(n for c in checks if c for n in c.get("notes", ()))
            tasks, spans, run = [], [], []
            for tr, vals, chk in zip(batch, values, checks):
                if chk is not None:
                    tr.set_user_attr("margins", chk["margins"])
                    if "failed" in chk:
                        tr.set_user_attr("message", chk["failed"][:500])
                        study.tell(tr, state=TrialState.FAIL)
                        _report(progress, tr, {"failed": chk["failed"]})
                        continue
                    bad = any(v > 0 for v in chk["constraints"].values())
                    unstable = chk["constraints"]["stable"] > 0
                    if bad and (unstable or not tr.user_attrs.get("start")):
                        tr.set_user_attr("pruned", "unstable" if unstable else "margins")
                        constrain(tr, chk["constraints"])
                        study.tell(tr, state=TrialState.PRUNED)
                        _report(progress, tr, {"pruned": tr.user_attrs["pruned"], "margins": chk["margins"]})
                        continue
                ts = problem.tasks(vals)
                spans.append((len(tasks), len(tasks) + len(ts)))
                tasks += ts
                run.append((tr, chk))
            rows = ev.map(tasks)
            for (tr, chk), (a, b) in zip(run, spans):
                j = problem.judge(rows[a:b])
                if "failed" in j:
                    tr.set_user_attr("message", j["failed"][:500])
                    study.tell(tr, state=TrialState.FAIL)
                else:
                    constrain(tr, {**j["constraints"], **(chk["constraints"] if chk else {})})
                    tr.set_user_attr("metrics", j["metrics"])
                    study.tell(tr, j["values"] if problem.objectives else j["value"])
                _report(progress, tr, j)
    finally:
        ev.close()

    done = [t for t in study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,))]
    pruned = study.get_trials(deepcopy=False, states=(TrialState.PRUNED,))
    feasible = [t for t in done if _feasible(t)]
    start = next((t for t in study.get_trials(deepcopy=False) if t.user_attrs.get("start")), None)
    if not feasible:
        raise NoFeasibleTrial(f"tune: none of the {len(done) + len(pruned)} finished trials ({len(done)} simulated, "
                              f"{len(pruned)} pruned by the margins) met the constraints "
                              f"(saturated fraction <= {problem.max_saturated:g}"
                              + (f", chattering <= {problem.max_chattering:g}" if problem.max_chattering is not None
                                 else "")
                              + (f", u_max <= {problem.max_u:g}" if problem.max_u is not None else "")
                              + (f"; {problem.limits.describe()} on every case" if problem.limits is not None else "")
                              + "): accepted are looser constraints or other ranges")
    front = _pareto(feasible) if problem.objectives else []
    best = min(front or feasible, key=lambda t: (t.values[0], t.number))
    started = start is not None and start.state == TrialState.COMPLETE
    return Outcome(best_params={p: best.params[p] for p in problem.params}, best_value=float(best.values[0]),
                   start_value=float(start.values[0]) if started else None,
                   start_values=[float(v) for v in start.values] if started else None,
                   feasible_values=[[float(v) for v in t.values] for t in feasible],
                   start_feasible=bool(started and _feasible(start)),
                   pareto=[{"trial": t.number, "params": {p: t.params[p] for p in problem.params},
                            "objectives": dict(zip(problem.names, (float(v) for v in t.values))),
                            "margins": t.user_attrs.get("margins")}
                           for t in sorted(front, key=lambda t: tuple(t.values))],
                   trials=len(finished()), feasible=len(feasible), best_metrics=best.user_attrs.get("metrics", {}),
                   start_metrics=None if start is None else start.user_attrs.get("metrics"),
                   study_name=problem.key(), pruned=len(pruned), best_margins=best.user_attrs.get("margins"),
                   start_margins=None if start is None else start.user_attrs.get("margins"),
                   margin_notes=tuple(sorted(notes)))


def _pareto(trials: list) -> list:
    """The trials no other one dominates (<= in every objective, < in one)."""
    def dominates(a, b):
        return all(x <= y for x, y in zip(a.values, b.values)) and any(x < y for x, y in zip(a.values, b.values))

    return [t for t in trials if not any(dominates(o, t) for o in trials if o is not t)]


def _report(progress, tr, j):
    if progress is not None:
        progress(tr.number, j)


def _check_margins(problem: Problem, values: list, ev: Evaluator) -> list:
    """Per trial: None (no margin constraints), or ``margins`` (the worst case over the cases,
    :func:`linmotor.sweeps.margins.summary`), ``constraints`` and ``notes``, or ``failed``."""
    from . import margins as M

    if problem.limits is None:
        return [None] * len(values)
    tasks, spans = [], []
    for vals in values:
        ts = problem.tasks(vals)
        spans.append((len(tasks), len(tasks) + len(ts)))
        tasks += ts
    rows = ev.map(tasks, M.case_margins)
    out = []
    for a, b in spans:
        rs = rows[a:b]
        failed = [r for r in rs if r["status"] == "failed"]
        if any(r["status"] == "no_linear_part" for r in rs):
            out.append(None)   # the caller checked this before: tuned without margin constraints
            continue
        if failed:
            out.append({"failed": f"loop analysis: {failed[0]['message']}", "margins": None})
            continue
        w = M.worst(rs)
        out.append({"margins": M.summary(w), "constraints": M.constraints(w, problem.limits),
                    "notes": tuple(r["note"] for r in rs if r.get("note"))})
    return out


def snippet(controller: str, preset: str, params: dict, name: str | None = None) -> str:
    """The tuned controller as a scenario-file entry."""
    import tomli_w

    body = tomli_w.dumps({"controllers": [{"name": name or f"{controller}-tuned", "preset": preset,
                                           "params": {k: float(v) for k, v in params.items()}}]})
    return body


def evaluate(problem: Problem, values: dict, cases: list, base_text: str, workers: int = 1) -> list:
    """Records of the controller with ``values`` on other cases (e.g. a payload sweep)."""
    p = Problem(base_text=base_text, base_label="", controller=problem.controller, params=problem.params,
                ranges=problem.ranges, cases=cases, start=problem.start, plugin_dir=problem.plugin_dir)
    ev = Evaluator(p, workers)
    try:
        rows = ev.map(p.tasks(values))
    finally:
        ev.close()
    return rows


def finite(x) -> bool:
    return isinstance(x, (int, float)) and math.isfinite(x)
