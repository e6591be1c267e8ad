"""The result of a run: data only, with tables, files and a quick plot."""

from __future__ import annotations

import io
import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .. import metrics as _metrics
from .run_info import RunInfo


#: the columns of :meth:`Result.to_pandas` (after its index ``t`` [s], the sample instants), with
#: their units (``{u}``: the run's input unit, V or N) and meanings; docs/results.md shows this
#: table (a test compares the two). Then the plant's extra states (:data:`STATE_COLUMNS`) and the
#: controller's signals, ``ctrl.<name>``, with the units their controller declares.
COLUMNS = {
    "y_d": ("m", "desired position (the reference, through its initialization filter if any)"),
    "yd_d": ("m/s", "desired velocity"),
    "ydd_d": ("m/s^2", "desired acceleration"),
    "yddd_d": ("m/s^3", "desired jerk"),
    "x": ("m", "true position (of the side the encoder reads)"),
    "v": ("m/s", "true velocity (of the same side)"),
    "y": ("m", "measured position (the encoder's count)"),
    "v_meas": ("m/s", "measured velocity the controller uses"),
    "e": ("m", "true tracking error x - y_d"),
    "e_meas": ("m", "measured tracking error y - y_d (what the controller sees)"),
    "u_cmd": ("{u}", "commanded input, before saturation"),
    "u": ("{u}", "applied input over [t_k, t_k+1) (after saturation and delay)"),
}
#: the plant's extra state columns (a LuGre term's bristle states z1, z2, ...; a flexible mode; a
#: current loop): their units
STATE_COLUMNS = {"x_motor": "m", "v_motor": "m/s", "z": "m", "x_load": "m", "v_load": "m/s", "F_applied": "N"}


def pretty_unit(unit: str) -> str:
    """A unit as a figure writes it: m/s^2 as m/s², um as µm, ohm as Ω."""
    return unit.replace("^2", "²").replace("^3", "³").replace("um", "µm").replace("ohm", "Ω")


def state_unit(name: str) -> str | None:
    """The unit of an extra state column (``z1``: a bristle state [m])."""
    if name in STATE_COLUMNS:
        return STATE_COLUMNS[name]
    return STATE_COLUMNS["z"] if name[:1] == "z" and name[1:].isdigit() else None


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
    def columns(self) -> dict:
        """Every column of :meth:`to_pandas` by name: ``(array, unit, meaning)`` (unit None where the
        controller declares none)."""
        u = self.info.u_unit
        data = {"y_d": self.ref[:, 0], "yd_d": self.ref[:, 1], "ydd_d": self.ref[:, 2], "yddd_d": self.ref[:, 3],
                "x": self.x, "v": self.v, "y": self.y, "v_meas": self.v_meas, "e": self.e, "e_meas": self.e_meas,
                "u_cmd": self.u_cmd, "u": self.u}
        out = {k: (data[k], unit.replace("{u}", u), meaning) for k, (unit, meaning) in COLUMNS.items()}
        names = self.info.state_names   # with a flexible mode or a current loop
        first = 0 if names and self.info.position_state != 0 else 2  # x, v are the load's: the motor's too
        for j in range(first, self.state.shape[1]):
            name = names[j] if names else f"z{j - 1}"
            out[name] = (self.state[:, j], state_unit(name), "plant state")
        units = self.info.signal_units or {}
        for k, val in self.signals.items():
            out[f"ctrl.{k}"] = (val, units.get(k), f"{self.controller}'s signal {k}")
        return out

    def units(self) -> dict:
        """The unit of the index ``t`` and of every column of :meth:`to_pandas` (None: not declared)."""
        return {"t": "s", **{k: unit for k, (_, unit, _) in self.columns().items()}}

    def to_pandas(self):
        """A DataFrame indexed by time ``t`` [s] with every recorded signal (columns and units:
        :data:`COLUMNS`, docs/results.md).

        ``attrs["units"]`` holds the unit of the index and of each column, ``attrs["info"]`` the
        run's :class:`RunInfo` as a dict.
        """
        import pandas as pd

        cols = self.columns()
        df = pd.DataFrame({k: v[0] for k, v in cols.items()}, index=pd.Index(self.t, name="t"))
        df.attrs["units"] = self.units()
        df.attrs["info"] = self.info.to_dict()
        return df

    def save(self, path) -> Path:
        """Write to ``path`` (.npz, added to a file name without it; a device such as /dev/null is
        written through as named): arrays plus JSON metadata (``meta``: :meth:`RunInfo.to_dict`)."""
        path = Path(path)
        if path.suffix != ".npz" and not (path.exists() and not path.is_file() and not path.is_dir()):
            path = path.with_suffix(".npz")
        meta = {
            "meta": self.info.to_dict(), "windows": self.windows, "final_window": list(self.final_window),
            "period": self.period, "status": self.status, "signal_names": list(self.signals),
        }
        arrays = {f"sig_{i}": v for i, v in enumerate(self.signals.values())}
        from ..files import atomic_write

        through = path.exists() and not path.is_file()  # a device: a zip archive needs a seekable file
        with atomic_write(path, "wb") as f:
            dest = io.BytesIO() if through else f
            np.savez_compressed(
                dest, t=self.t, ref=self.ref, state=self.state, y=self.y, v_meas=self.v_meas,
                u_cmd=self.u_cmd, u=self.u, meta=np.array(json.dumps(meta, default=float)), **arrays,
            )
            if through:
                f.write(dest.getvalue())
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
        """The error figure of the run: the tracking error e = x - y_d and the measured one
        e_meas = y - y_d [µm], the input [V or N], and chosen controller signals (each with its
        unit), against time [s]. Returns the matplotlib Figure (drawn on ``ax``, a sequence of
        ``2 + len(signals)`` axes, when given)."""
        import matplotlib.pyplot as plt

        unknown = [s for s in signals if s not in self.signals]
        if unknown:
            raise ValueError(f"signals = {list(signals)!r} is invalid: {unknown[0]!r} is not a signal of "
                             f"{self.controller}; accepted are {', '.join(self.signals) or 'none'}")
        n = 2 + len(signals)
        if ax is None:
            fig, ax = plt.subplots(n, 1, sharex=True, figsize=(8, 2.2 * n + 0.4), squeeze=False)
            ax = ax[:, 0]
        else:
            ax = list(ax)
            if len(ax) != n:
                raise ValueError(f"ax has {len(ax)} axes: accepted are {n} (error, input and one per signal)")
            fig = ax[0].figure
        ax[0].plot(self.t, self.e * 1e6, lw=0.8, label="e = x − y_d (true)")
        ax[0].plot(self.t, self.e_meas * 1e6, lw=0.6, alpha=0.7, label="e_meas = y − y_d (measured)")
        ax[0].set_ylabel("tracking error [µm]")
        ax[0].legend(fontsize=7, loc="upper right")
        ax[0].set_title(self.info.label)
        u = self.info.u_unit
        ax[1].plot(self.t, self.u_cmd, lw=0.6, alpha=0.7, label="commanded")
        ax[1].plot(self.t, self.u, lw=0.8, label="applied")
        ax[1].set_ylabel(f"input u [{u}]")
        ax[1].legend(fontsize=7, loc="upper right")
        units = self.info.signal_units or {}
        for a, name in zip(ax[2:], signals):
            a.plot(self.t, self.signals[name], lw=0.8)
            unit = units.get(name)
            a.set_ylabel(f"{name} [{pretty_unit(unit)}]" if unit else name)
        ax[-1].set_xlabel("time t [s]")
        for a in ax:
            a.grid(True, alpha=0.3)
        fig.tight_layout()
        return fig


#: the entries of a saved result's archive (besides one ``sig_<i>`` per controller signal)
ARRAYS = ("t", "ref", "state", "y", "v_meas", "u_cmd", "u", "meta")


def load_result(path) -> Result:
    """A run saved with :meth:`Result.save` (``linmotor run --out`` writes one .npz per run).

    Raises
    ------
    ValueError
        One line naming the file: missing, unreadable, or not a linmotor result.
    """
    from ..files import check_input_file

    import zipfile

    what = "a linmotor result (.npz written by Result.save or linmotor run --out)"
    p = check_input_file(path, what, max_bytes=1 << 40)
    if not zipfile.is_zipfile(p):
        raise ValueError(f"{path}: is not an .npz archive; accepted is {what}")
    try:
        with np.load(p, allow_pickle=False) as d:
            missing = [k for k in ARRAYS if k not in d.files]
        if missing:
            raise ValueError(f"{path}: lacks the entries {', '.join(map(repr, missing))}; accepted is {what}")
        return Result.load(p)
    except ValueError as exc:
        if str(exc).startswith(f"{path}: "):
            raise
        raise ValueError(f"{path}: cannot be read as {what}: {' '.join(str(exc).split())[:160]}") from None
    except Exception as exc:  # noqa: BLE001 - whatever is wrong with the archive, the file is not a result
        raise ValueError(f"{path}: cannot be read as {what}: {type(exc).__name__}: "
                         f"{' '.join(str(exc).split())[:160]}") from None
