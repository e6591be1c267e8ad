"""Ordinary least squares with the standard covariance and t-based 95 % intervals.

``theta = argmin ||y - X theta||``, ``cov = s^2 (X^T X)^-1`` with ``s^2 = RSS / (n - p)``,
half-width ``t_{0.975, n-p} sqrt(cov_ii)``. The columns are scaled to unit norm before the
solve, so the condition number reported is that of the column-normalized regression (the
number that says whether the excitation separates the parameters, independent of units).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class OLSFit:
    """An ordinary least-squares fit: estimates, covariance, 95 % intervals."""

    names: tuple
    theta: np.ndarray
    cov: np.ndarray
    ci95: np.ndarray          # (p, 2) lower, upper
    residual_rms: float
    dof: int
    condition_number: float
    rank: int
    residuals: np.ndarray

    @property
    def halfwidth(self) -> np.ndarray:
        return 0.5 * (self.ci95[:, 1] - self.ci95[:, 0])

    def correlation(self) -> np.ndarray:
        """Correlation matrix of the estimates (from the covariance)."""
        sd = np.sqrt(np.clip(np.diag(self.cov), 0.0, None))
        with np.errstate(divide="ignore", invalid="ignore"):
            c = self.cov / np.outer(sd, sd)
        return np.nan_to_num(c, nan=0.0)

    def as_dict(self) -> dict:
        return {n: float(v) for n, v in zip(self.names, self.theta)}


def t_quantile(dof: int, level: float = 0.95) -> float:
    from scipy.stats import t

    return float(t.ppf(0.5 + level / 2.0, dof))


def covariance(X: np.ndarray, residuals: np.ndarray, dof: int):
    """s^2 (X^T X)^+ with column scaling; returns (cov, condition number, rank)."""
    scale = np.linalg.norm(X, axis=0)
    scale[scale == 0.0] = 1.0
    Xs = X / scale
    _, sv, vt = np.linalg.svd(Xs, full_matrices=False)
    tol = sv[0] * max(X.shape) * np.finfo(float).eps if sv.size else 0.0
    rank = int(np.sum(sv > tol))
    cond = float(sv[0] / sv[-1]) if sv.size and sv[-1] > 0 else float("inf")
    s2 = float(residuals @ residuals) / max(dof, 1)
    inv = np.where(sv > tol, 1.0 / np.where(sv > tol, sv, 1.0) ** 2, np.inf)
    covs = (vt.T * np.where(np.isfinite(inv), inv, 0.0)) @ vt * s2
    if rank < X.shape[1]:  # a direction the data do not see: its interval is unbounded
        null = vt[rank:]
        unseen = np.any(np.abs(null) > 1e-8, axis=0)
        covs[unseen, :] = np.inf
        covs[:, unseen] = np.inf
    return covs / np.outer(scale, scale), cond, rank


def ols(X, y, names, level: float = 0.95) -> OLSFit:
    """Fit ``y ~ X theta`` by least squares (numpy.linalg.lstsq) with standard intervals.

    Raises ValueError if there are not more rows than columns.
    """
    X = np.asarray(X, dtype=float)
    y = np.asarray(y, dtype=float)
    n, p = X.shape
    if n <= p:
        raise ValueError(f"{n} rows for {p} parameters: accepted is more rows than parameters")
    scale = np.linalg.norm(X, axis=0)
    scale[scale == 0.0] = 1.0
    th_s, *_ = np.linalg.lstsq(X / scale, y, rcond=None)
    theta = th_s / scale
    r = y - X @ theta
    cov, cond, rank = covariance(X, r, n - p)
    dof = n - rank
    hw = t_quantile(dof, level) * np.sqrt(np.clip(np.diag(cov), 0.0, None))
    ci = np.column_stack((theta - hw, theta + hw))
    return OLSFit(tuple(names), theta, cov, ci, float(np.sqrt(np.mean(r * r))), dof, cond, rank, r)


def separability_warnings(fit: OLSFit, labels: dict | None = None, threshold: float = 0.98) -> list[str]:
    """Words for pairs of estimates the data cannot tell apart (|correlation| > threshold)."""
    labels = labels or {}
    out = []
    c = fit.correlation()
    p = len(fit.names)
    if fit.rank < p:
        out.append(f"the regression is rank-deficient ({fit.rank} independent directions for {p} parameters): "
                   "the excitation does not determine every parameter")
    for i in range(p):
        for j in range(i + 1, p):
            rho = c[i, j]
            if np.isfinite(rho) and abs(rho) > threshold:
                a, b = labels.get(fit.names[i], fit.names[i]), labels.get(fit.names[j], fit.names[j])
                out.append(f"the excitation cannot separate {a} from {b}: their estimates are correlated at "
                           f"{rho:+.4f}, so only a combination of the two is determined")
    return out
