"""The result of a run: data only, with tables, files and a quick plot."""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .. import metrics as _metrics
from .run_info import RunInfo


@dataclass(frozen=True)
class Result:
    """Sampled record of one closed-loop run, one row per control sample t_k = k*Ts.

    Attributes
    ----------
    t : (n,) sample instants [s]
    ref : (n, 4) desired position, velocity, acceleration, jerk at t_k
    state : (n, n_states) true plant state at t_k: position [m], velocity [m/s], bristle states
    y, v_meas : (n,) measured position [m] and velocity [m/s] used by the controller
    u_cmd : (n,) commanded input [V] (before saturation)
    u : (n,) input [V] applied over [t_k, t_{k+1}) (after saturation, and delay if any)
    signals : dict of (n,) arrays, the controller's internal signals
    info : :class:`~linmotor.sim.run_info.RunInfo`: scenario, controller, Ts, substeps, delay,
        u_max, resolution, duration, backend, title, status, ... (how the run was made and ended)
    windows : dict name -> list of (t0, t1) windows for windowed metrics
    final_window : (t0, t1) for e_F
    period : task period [s] of a periodic reference, or None

    A Result is built once, by the engine (or :meth:`load`), and not changed afterwards: a
    title, a scenario name or extra windows are arguments of ``simulate`` / ``Scenario.run``.
    """

    t: np.ndarray
    ref: np.ndarray
    state: np.ndarray
    y: np.ndarray
    v_meas: np.ndarray
    u_cmd: np.ndarray
    u: np.ndarray
    signals: dict
    info: RunInfo
    windows: dict = field(default_factory=dict)
    final_window: tuple = (0.0, 0.0)
    period: float | None = None

    # ---- derived signals -------------------------------------------------------------
    @property
    def x(self) -> np.ndarray:
        """True position [m] (of the side the encoder reads, see ``info.position_state``)."""
        return self.state[:, self.info.position_state]

    @property
    def v(self) -> np.ndarray:
        """True velocity [m/s] (of the same side as :attr:`x`)."""
        return self.state[:, self.info.position_state + 1]

    @property
    def e(self) -> np.ndarray:
        """Tracking error x - y_d [m] (true position)."""
        return self.x - self.ref[:, 0]

    @property
    def e_meas(self) -> np.ndarray:
        """Measured tracking error y - y_d [m] (what the controller sees)."""
        return self.y - self.ref[:, 0]

    @property
    def duration(self) -> float:
        """Simulated time [s] (``info.duration``)."""
        return float(self.info.duration)

    @property
    def controller(self) -> str:
        """The controller's name (``info.controller``)."""
        return self.info.controller

    @property
    def status(self) -> str:
        """'ok' or the reason the run stopped (``info.status``)."""
        return self.info.status

    def metrics(self, window: tuple | None = None) -> dict:
        """Standard metrics (see :func:`linmotor.metrics.summary`), or over a window."""
        if window is None:
            return _metrics.summary(self)
        return _metrics.window_metrics(self.t, self.e, self.u, *window)

    # ---- tables and files ------------------------------------------------------------
    def to_pandas(self):
        """A DataFrame indexed by time with every recorded signal."""
        import pandas as pd

        cols = {
            "y_d": self.ref[:, 0], "yd_d": self.ref[:, 1], "ydd_d": self.ref[:, 2], "yddd_d": self.ref[:, 3],
            "x": self.x, "v": self.v, "y": self.y, "v_meas": self.v_meas,
            "e": self.e, "u_cmd": self.u_cmd, "u": self.u,
        }
        names = self.info.state_names   # with a flexible mode or a current loop
        for j in range(2, self.state.shape[1]):
            cols[names[j] if names else f"z{j - 1}"] = self.state[:, j]
        for k, val in self.signals.items():
            cols[f"ctrl.{k}"] = val
        return pd.DataFrame(cols, index=pd.Index(self.t, name="t"))

    def save(self, path) -> Path:
        """Write to ``path`` (.npz): arrays plus JSON metadata (``meta``: :meth:`RunInfo.to_dict`)."""
        path = Path(path)
        if path.suffix != ".npz":
            path = path.with_suffix(".npz")
        meta = {
            "meta": self.info.to_dict(), "windows": self.windows, "final_window": list(self.final_window),
            "period": self.period, "status": self.status, "signal_names": list(self.signals),
        }
        arrays = {f"sig_{i}": v for i, v in enumerate(self.signals.values())}
        from ..files import atomic_write

        with atomic_write(path, "wb") as f:
            np.savez_compressed(
                f, t=self.t, ref=self.ref, state=self.state, y=self.y, v_meas=self.v_meas,
                u_cmd=self.u_cmd, u=self.u, meta=np.array(json.dumps(meta, default=float)), **arrays,
            )
        return path

    @classmethod
    def load(cls, path) -> "Result":
        """Read a result written by :meth:`save`."""
        with np.load(path, allow_pickle=False) as d:
            meta = json.loads(str(d["meta"]))
            sigs = {name: d[f"sig_{i}"] for i, name in enumerate(meta["signal_names"])}
            return cls(
                t=d["t"], ref=d["ref"], state=d["state"], y=d["y"], v_meas=d["v_meas"],
                u_cmd=d["u_cmd"], u=d["u"], signals=sigs,
                info=RunInfo.from_dict(meta["meta"], status=meta["status"]),
                windows={k: [tuple(w) for w in v] for k, v in meta["windows"].items()},
                final_window=tuple(meta["final_window"]), period=meta["period"],
            )

    def plot(self, signals: tuple = (), ax=None):
        """Tracking error [um] and input [V] against time (plus chosen controller signals)."""
        import matplotlib.pyplot as plt

        n = 2 + len(signals)
        if ax is None:
            fig, ax = plt.subplots(n, 1, sharex=True, figsize=(8, 2.2 * n), squeeze=False)
            ax = ax[:, 0]
        ax[0].plot(self.t, self.e * 1e6, lw=0.8)
        ax[0].set_ylabel("e [um]")
        ax[0].set_title(self.info.label)
        ax[1].plot(self.t, self.u, lw=0.8, label="applied")
        ax[1].set_ylabel("u [V]")
        for a, name in zip(ax[2:], signals):
            a.plot(self.t, self.signals[name], lw=0.8)
            a.set_ylabel(name)
        ax[-1].set_xlabel("t [s]")
        for a in ax:
            a.grid(True, alpha=0.3)
        return ax
