"""What the runs of a batch share: values computed once and reused by every run whose inputs are
equal to the ones they were computed from.

Inside ``with using(memo):`` (a sweep's worker, :mod:`linmotor.sweeps.runner`) the engine asks the
memo before it computes

* the reference's rows at the sample times (``"rows"``: the reference started from the plant's
  initial state, the number of samples and the sample period),
* the check of a reference's trajectory (``"trajectory"``: the same key),
* the choice of ``substeps = 'auto'`` (``"substeps"``: the stage, the controller, the reference,
  the pilot run's number of samples and the run's options: everything the pilot run and the
  estimate read),
* the sample times and the metrics' masks of those times (:mod:`linmotor.metrics`),
* a scenario file's parsed text (``"toml"``: the text itself; :mod:`linmotor.scenarios.extends`).

A key is made of the parts themselves: linmotor's stages, controllers, references and options
are frozen dataclasses, equal when their values are, so two runs share a value exactly when
the computation would see the same inputs, and the shared value is the one each run would have
computed alone (bit for bit: the same deterministic computation on equal inputs). A key that
cannot be hashed (a plugin's part with an unhashable field) is not shared: the value is
computed for that run. Outside ``using`` nothing is kept. Arrays handed out are the run's own
copies (a run may write to its arrays); the memo keeps at most ``entries`` values, the least
recently used dropped first.
"""

from __future__ import annotations

from collections import OrderedDict
from contextlib import contextmanager
from contextvars import ContextVar

import numpy as np

__all__ = ["Memo", "active", "get", "rows", "times", "using"]


class Memo:
    """Values by key, at most ``entries`` of them (least recently used dropped first); ``hits``
    and ``misses`` count the lookups."""

    def __init__(self, entries: int = 32):
        self.entries = int(entries)
        self.values: OrderedDict = OrderedDict()
        self.hits = 0
        self.misses = 0

    def get(self, key, make):
        try:
            v = self.values[key]
        except KeyError:
            self.misses += 1
            v = make()
            self.values[key] = v
            while len(self.values) > self.entries:
                self.values.popitem(last=False)
            return v
        self.hits += 1
        self.values.move_to_end(key)
        return v

    def clear(self) -> None:
        self.values.clear()


_CURRENT: ContextVar = ContextVar("linmotor_shared_memo", default=None)


@contextmanager
def using(memo: Memo):
    """Runs inside share values through ``memo``."""
    token = _CURRENT.set(memo)
    try:
        yield memo
    finally:
        _CURRENT.reset(token)


def active() -> bool:
    """Whether values are shared here (inside :func:`using`)."""
    return _CURRENT.get() is not None


def get(kind: str, key: tuple, make):
    """``make()``, or the value an earlier call with an equal ``(kind, key)`` made, inside
    :func:`using`; always ``make()`` outside it or when the key cannot be hashed."""
    memo = _CURRENT.get()
    if memo is None:
        return make()
    k = (kind, *key)
    try:
        hash(k)
    except TypeError:
        return make()
    return memo.get(k, make)


def times(n: int, Ts: float) -> np.ndarray:
    """The sample times ``k Ts``, ``k = 0 ... n-1`` (one array for every run of a batch with the same
    ``n`` and ``Ts``: the metrics' masks of these times are then computed once)."""
    return get("times", (int(n), float(Ts)), lambda: np.arange(n) * Ts)


def rows(reference, n: int, Ts: float, make) -> np.ndarray:
    """The reference's rows at the sample times (``make()``), as this run's own copy."""
    r = get("rows", (reference, int(n), float(Ts)), make)
    return r.copy() if active() else r
