"""Drawing the varied values of a sweep: a full grid, or ``samples`` points of a design.

A design gives points ``u`` of the unit hypercube (one column per varied key path):
``random`` (independent uniforms, numpy's PCG64), ``lhs`` (Latin hypercube) or ``sobol``
(scrambled Sobol' sequence), both from :mod:`scipy.stats.qmc`. Each column is mapped through
the inverse distribution function of its ``[[vary]]`` entry. ``grid`` is the Cartesian
product of each entry's values (listed values, the integers of a range, or ``points`` values
of a distribution: equally spaced, log-spaced, or the normal's quantiles at (i + 1/2)/points).
"""

from __future__ import annotations

import itertools
import math

import numpy as np


def unit_points(design: str, n: int, d: int, seed: int) -> np.ndarray:
    """``(n, d)`` points of the unit hypercube [0, 1)^d drawn by ``design``."""
    if design == "random":
        return np.random.default_rng(seed).random((n, d))
    from scipy.stats import qmc

    cls = qmc.LatinHypercube if design == "lhs" else qmc.Sobol
    try:
        engine = cls(d, scramble=True, rng=np.random.default_rng(seed))
    except TypeError:  # scipy < 1.15 names the generator seed=
        engine = cls(d, scramble=True, seed=np.random.default_rng(seed))
    if design == "sobol":
        return engine.random_base2(int(round(math.log2(n))))
    return engine.random(n)


def _plain(x):
    """numpy scalars as Python numbers (TOML and JSON friendly)."""
    if isinstance(x, np.integer):
        return int(x)
    if isinstance(x, np.floating):
        return float(x)
    return x


def column(v, u: np.ndarray) -> list:
    """Values of one [[vary]] entry ``v`` at the unit points ``u`` (inverse CDF)."""
    u = np.clip(u, 0.0, np.nextafter(1.0, 0.0))
    if v.values is not None or v.choice is not None:
        opts = v.values if v.values is not None else v.choice
        return [opts[int(i)] for i in np.floor(u * len(opts))]
    if v.integers is not None:
        lo, hi = v.integers
        return [int(lo + i) for i in np.floor(u * (hi - lo + 1))]
    if v.uniform is not None:
        lo, hi = v.uniform
        return [float(x) for x in lo + u * (hi - lo)]
    if v.loguniform is not None:
        lo, hi = v.loguniform
        return [float(x) for x in np.exp(math.log(lo) + u * (math.log(hi) - math.log(lo)))]
    from scipy.stats import norm

    mean, std = v.normal
    tiny = np.finfo(float).tiny  # a point exactly at 0 would map to -inf
    return [float(x) for x in norm.ppf(np.maximum(u, tiny), loc=mean, scale=std)]


def axis(v) -> list:
    """The grid values of one [[vary]] entry."""
    if v.values is not None or v.choice is not None:
        return list(v.values if v.values is not None else v.choice)
    if v.integers is not None:
        return list(range(v.integers[0], v.integers[1] + 1))
    n = v.points
    if v.uniform is not None:
        return [float(x) for x in np.linspace(v.uniform[0], v.uniform[1], n)]
    if v.loguniform is not None:
        return [float(x) for x in np.geomspace(v.loguniform[0], v.loguniform[1], n)]
    from scipy.stats import norm

    return [float(x) for x in norm.ppf((np.arange(n) + 0.5) / n, loc=v.normal[0], scale=v.normal[1])]


def axis_length(v) -> int:
    """The number of grid values of one [[vary]] entry, without making them."""
    if v.values is not None or v.choice is not None:
        return len(v.values if v.values is not None else v.choice)
    if v.integers is not None:
        return int(v.integers[1]) - int(v.integers[0]) + 1
    return int(v.points or 0)


def count(cfg) -> int:
    """The number of cases ``cfg`` expands to, computed before any is drawn."""
    if cfg.design == "grid":
        return math.prod(axis_length(v) for v in cfg.vary)
    return int(cfg.samples or 0)


def draw(cfg) -> list[tuple]:
    """The varied values of every case, one tuple per case (in the order of ``cfg.vary``)."""
    if cfg.design == "grid":
        return [tuple(_plain(x) for x in p) for p in itertools.product(*(axis(v) for v in cfg.vary))]
    u = unit_points(cfg.design, cfg.samples, len(cfg.vary), cfg.seed)
    cols = [column(v, u[:, j]) for j, v in enumerate(cfg.vary)]
    return [tuple(_plain(c[i]) for c in cols) for i in range(u.shape[0])]
