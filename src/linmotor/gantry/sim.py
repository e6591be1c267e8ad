"""One closed-loop run of a two-axis gantry: each axis prepared and assembled by the one-axis engine,
both run together by the compiled gantry loop (:mod:`linmotor.gantry.loop`).

Each axis is a :class:`~linmotor.plant.stage.Stage` with its controller and its coordinate of the
path (a :class:`~linmotor.gantry.path.PathAxis`, through the initialization filter when the
scenario asks for one); :func:`linmotor.sim.engine.prepare` checks and samples it exactly as a
one-axis run, :func:`linmotor.sim.engine.loop_inputs` builds its bundles and
:func:`linmotor.sim.engine.assemble` its :class:`~linmotor.sim.result.Result` from what the loop
recorded.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from .. import validate as V
from ..components import check_fields, spec
from ..control.base import Controller
from ..plant.stage import Stage
from ..reference.base import Reference
from ..sim import SimOptions
from ..sim.diagnosis import diverged, step_failed
from ..sim.engine import assemble, loop_inputs, prepare
from ..sim.prepared import Outcome
from ..sim.status import OK
from . import contour_law as CL
from .path import AXES, Path


@dataclass(frozen=True)
class ContourLoop:
    """The cross-coupled contour loop (docs/gantry.md): gains per unit mass on the estimated contour
    error, and each axis's nominal mass in the input's unit per m/s^2 (V/(m/s^2) or kg)."""

    kp: float = field(default=0.0, metadata=spec("1/s^2", ge=0.0, doc="proportional contour gain per unit mass"))
    ki: float = field(default=0.0, metadata=spec("1/s^3", ge=0.0, doc="integral contour gain per unit mass"))
    kd: float = field(default=0.0, metadata=spec("1/s", ge=0.0, doc="derivative contour gain per unit mass"))
    mass_x: float = field(default=1.0, metadata=spec("{u}/(m/s^2)", gt=0.0, doc="X axis's nominal mass"))
    mass_y: float = field(default=1.0, metadata=spec("{u}/(m/s^2)", gt=0.0, doc="Y axis's nominal mass"))

    def __post_init__(self):
        check_fields(self)

    def params(self, Ts: float) -> np.ndarray:
        return CL.PARAMS.pack(on=1.0, Ts=Ts, kp=self.kp, ki=self.ki, kd=self.kd, mass_x=self.mass_x,
                              mass_y=self.mass_y)


@dataclass(frozen=True)
class GantryResult:
    """The run of both axes: each axis's one-axis :class:`~linmotor.sim.result.Result`, the path, and the
    contour loop's record (``eps_hat`` [m], its corrections ``u_c`` per axis) when it ran."""

    axes: dict            # "X", "Y" (or "X", "Y1", "Y2" of a dual-drive gantry) -> Result
    path: Path
    controller: str
    scenario: str = ""
    contour_record: dict = field(default_factory=dict)
    wall_s: float = 0.0
    frame: dict = field(default_factory=dict)   # a dual-drive gantry's rail_spacing and x_mid [m]

    @property
    def t(self) -> np.ndarray:
        return self.axes["X"].t

    def position(self) -> tuple[np.ndarray, np.ndarray]:
        """The true tool position (x, y) [m] at the sample instants (a dual-drive gantry's tool at
        y = (y1 + y2)/2 + x_c phi on the beam, phi = (y2 - y1)/L, x_c = x - x_mid)."""
        x = self.axes["X"].x
        if "Y" in self.axes:
            return x, self.axes["Y"].x
        y1, y2 = self.axes["Y1"].x, self.axes["Y2"].x
        return x, 0.5 * (y1 + y2) + (x - self.frame["x_mid"]) * (y2 - y1) / self.frame["rail_spacing"]

    def desired(self) -> tuple[np.ndarray, np.ndarray]:
        """The desired point (x, y) [m] at the sample instants."""
        return self.axes["X"].ref[:, 0], self.axes["Y" if "Y" in self.axes else "Y1"].ref[:, 0]

    def contour(self) -> tuple[np.ndarray, np.ndarray]:
        """Signed contour error [m] and nearest path point of the true position at each sample."""
        return self.path.contour(*self.position())


class GantryDiverged(RuntimeError):
    """A gantry run stopped because one axis failed; ``result`` is that axis's partial Result."""

    def __init__(self, message: str, axis: str, result):
        super().__init__(message)
        self.axis = axis
        self.result = result


def axis_references(path: Path, init_filter=None) -> tuple:
    """Each axis's reference: its coordinate of the path, through ``init_filter`` (an
    ``(beta)`` tuple of the initialization filter, or None)."""
    from .. import components as C

    refs = []
    for i in range(2):
        r: Reference = path.axis(i)
        if init_filter is not None:
            r = C.entry("init_filter").make(inner=r, beta=tuple(init_filter))
        refs.append(r)
    return tuple(refs)


def _frame(path: Path, t: np.ndarray) -> np.ndarray:
    tan, nrm, kappa = path.frame(t)
    out = np.zeros((len(t), CL.N_FRAME))
    F = CL.FR
    out[:, F.tx], out[:, F.ty], out[:, F.nx], out[:, F.ny], out[:, F.kappa] = tan[:, 0], tan[:, 1], nrm[:, 0], \
        nrm[:, 1], kappa
    return out


def simulate_gantry(stages: tuple, controllers: tuple, path: Path, duration: float, options: SimOptions, *,
                    references: tuple | None = None, contour: ContourLoop | None = None, scenario: str = "",
                    name: str | None = None) -> GantryResult:
    """Run the X and Y axes (``stages``, ``controllers``: one each, X first) along ``path``.

    ``references``: each axis's reference (default: its coordinate of the path); ``contour``: the
    cross-coupled contour loop (None: the axes run independently). Raises :class:`GantryDiverged`
    when an axis fails.
    """
    if len(stages) != 2 or len(controllers) != 2:
        raise ValueError(f"stages, controllers = {len(stages)}, {len(controllers)} entries are invalid: accepted "
                         "is one of each per axis (X, Y)")
    for s in stages:
        if not isinstance(s, Stage):
            raise ValueError(f"stage = {s!r} is invalid: accepted is a Stage")
    for c in controllers:
        if not isinstance(c, Controller):
            raise ValueError(f"controller = {c!r} is invalid: accepted is a Controller")
    if options.backend != "compiled":
        raise ValueError(f"sim.backend = {options.backend!r} is invalid for a gantry: accepted is 'compiled'")
    V.positive("duration", duration)
    refs = references if references is not None else axis_references(path)
    preps = [prepare(stages[i], controllers[i], refs[i], duration, options) for i in range(2)]
    from numba.core.registry import CPUDispatcher

    lis = [loop_inputs(p) for p in preps]
    for i, li in enumerate(lis):
        if not isinstance(li.step, CPUDispatcher):
            raise ValueError(f"controller {controllers[i].name!r} of axis {AXES[i]}: its step is a Python function; "
                             "accepted for a gantry is a compiled (numba) step")
    n = preps[0].n
    t = preps[0].t
    Ts = options.Ts
    if contour is None:
        cp = CL.PARAMS.pack(on=0.0, Ts=Ts, kp=0.0, ki=0.0, kd=0.0, mass_x=1.0, mass_y=1.0)
        frame, rec = np.zeros((1, CL.N_FRAME)), np.zeros((1, 3))
    else:
        cp, frame, rec = contour.params(Ts), _frame(path, t), np.zeros((n, 3))
    from .loop import Coupling, run_gantry

    cpl = Coupling(p=cp, s=CL.STATE.pack(integral=0.0, eps_prev=0.0), frame=frame, rec=rec)
    label = name or f"{controllers[0].name}/{controllers[1].name}"
    wall = time.perf_counter()
    try:
        status, k, bad = run_gantry(lis[0].step, lis[1].step, lis[0].control, lis[1].control, lis[0].plant,
                                    lis[1].plant, lis[0].sensor, lis[1].sensor, lis[0].limits, lis[1].limits,
                                    lis[0].out, lis[1].out, cpl)
    except MemoryError:
        raise
    except Exception as exc:  # noqa: BLE001 - the compiled kernels do not raise: a step did
        raise step_failed(label, exc) from None
    wall = time.perf_counter() - wall
    if status != OK:
        res = assemble(preps[bad], lis[bad], Outcome(int(status), int(k), "compiled", wall), scenario=scenario,
                       title=f"{scenario}: {label} ({AXES[bad]})")
        raise GantryDiverged(f"axis {AXES[bad]}: {diverged(res)}", AXES[bad], res)
    results = {AXES[i]: assemble(preps[i], lis[i], Outcome(OK, n, "compiled", wall), scenario=scenario,
                                 title=f"{scenario}: {label} ({AXES[i]})") for i in range(2)}
    crec = {} if contour is None else {"eps_hat": rec[:, 0].copy(), "u_c_x": rec[:, 1].copy(),
                                       "u_c_y": rec[:, 2].copy()}
    return GantryResult(axes=results, path=path, controller=label, scenario=scenario, contour_record=crec,
                        wall_s=wall)


@dataclass(frozen=True)
class Sync:
    """The synchronization loop of a dual-drive gantry's Y drives: ``u_1 += mass (kp d + kd d')`` and
    ``u_2 -= mass (kp d + kd d')`` with the measured d = y2 - y1 (the beam's yaw times L)."""

    kp: float = field(default=0.0, metadata=spec("1/s^2", ge=0.0, doc="proportional gain per unit mass"))
    kd: float = field(default=0.0, metadata=spec("1/s", ge=0.0, doc="derivative gain per unit mass"))
    mass: float = field(default=1.0, metadata=spec("{u}/(m/s^2)", gt=0.0, doc="nominal mass of one Y drive"))

    def __post_init__(self):
        check_fields(self)


@dataclass(frozen=True)
class HFrame:
    """The beam of a dual-drive gantry (linmotor.gantry.hframe): its mass with X's stator [kg], its yaw
    inertia about its centre [kg m^2], the spacing of the Y rails [m], the guides' yaw stiffness
    [N m/rad] and the X position at the beam's centre [m]."""

    beam_mass: float = field(metadata=spec("kg", ge=0.0))
    yaw_inertia: float = field(metadata=spec("kg m^2", gt=0.0))
    rail_spacing: float = field(metadata=spec("m", gt=0.0))
    yaw_stiffness: float = field(metadata=spec("N m/rad", ge=0.0))
    x_mid: float = field(default=0.0, metadata=spec("m"))

    def __post_init__(self):
        check_fields(self)


def simulate_hframe(stages: tuple, controllers: tuple, path: Path, duration: float, options: SimOptions,
                    frame: HFrame, *, references: tuple | None = None, contour: ContourLoop | None = None,
                    sync: Sync | None = None, scenario: str = "", name: str | None = None) -> GantryResult:
    """Run a dual-drive gantry: X, Y1, Y2 (``stages``, ``controllers``: one each, in that order) along
    ``path``, the Y drives on the beam of ``frame`` (each Y stage's motor: its mover alone)."""
    if len(stages) != 3 or len(controllers) != 3:
        raise ValueError(f"stages, controllers = {len(stages)}, {len(controllers)} entries are invalid: accepted "
                         "is one of each per axis (X, Y1, Y2)")
    if options.backend != "compiled":
        raise ValueError(f"sim.backend = {options.backend!r} is invalid for a gantry: accepted is 'compiled'")
    V.positive("duration", duration)
    names = ("X", "Y1", "Y2")
    for a, st in zip(names[1:], stages[1:]):
        pl = st.plant
        if pl.flexible is not None or pl.amplifier is not None or any(t.n_states for t in pl.forces):
            raise ValueError(f"axis {a}: a Y drive of a dual-drive gantry is invalid with a flexible mode, a current "
                             "loop or a force term with states (LuGre): accepted are its rigid mover and stateless "
                             "force terms")
        if pl.external.time_varying:
            raise ValueError(f"axis {a}: plant.external is invalid for a Y drive of a dual-drive gantry when it "
                             "varies in time: accepted is a constant bias")
    if references is None:
        rx, ry = axis_references(path)
        references = (rx, ry, ry)
    preps = [prepare(stages[i], controllers[i], references[i], duration, options) for i in range(3)]
    lis = [loop_inputs(p) for p in preps]
    from numba.core.registry import CPUDispatcher

    for i, li in enumerate(lis):
        if not isinstance(li.step, CPUDispatcher):
            raise ValueError(f"controller {controllers[i].name!r} of axis {names[i]}: its step is a Python function; "
                             "accepted for a gantry is a compiled (numba) step")
    n, t, Ts = preps[0].n, preps[0].t, options.Ts
    if contour is None:
        cp = CL.PARAMS.pack(on=0.0, Ts=Ts, kp=0.0, ki=0.0, kd=0.0, mass_x=1.0, mass_y=1.0)
        fr, rec = np.zeros((1, CL.N_FRAME)), np.zeros((1, 3))
    else:
        cp, fr, rec = contour.params(Ts), _frame(path, t), np.zeros((n, 3))
    m1, m2 = (stages[i].plant.motor.total_mass for i in (1, 2))
    mc = stages[0].plant.motor.total_mass
    L = frame.rail_spacing
    hf = CL.HFRAME.pack(mass=m1 + m2 + frame.beam_mass + mc, carriage_mass=mc,
                        inertia=frame.yaw_inertia + (m1 + m2) * (L / 2) ** 2, rail_spacing=L,
                        yaw_stiffness=frame.yaw_stiffness, x_mid=frame.x_mid)
    sy = CL.SYNC.pack(on=0.0 if sync is None else 1.0, kp=0.0 if sync is None else sync.kp,
                      kd=0.0 if sync is None else sync.kd, mass=1.0 if sync is None else sync.mass)
    from .hframe import Frame, run_hframe
    from .loop import Coupling

    cpl = Coupling(p=cp, s=CL.STATE.pack(integral=0.0, eps_prev=0.0), frame=fr, rec=rec)
    label = name or "/".join(c.name for c in controllers)
    wall = time.perf_counter()
    try:
        status, k, bad = run_hframe(*(li.step for li in lis), *(li.control for li in lis), *(li.plant for li in lis),
                                    *(li.sensor for li in lis), *(li.limits for li in lis), *(li.out for li in lis),
                                    cpl, Frame(p=hf, sync=sy))
    except MemoryError:
        raise
    except Exception as exc:  # noqa: BLE001 - the compiled kernels do not raise: a step did
        raise step_failed(label, exc) from None
    wall = time.perf_counter() - wall
    if status != OK:
        res = assemble(preps[bad], lis[bad], Outcome(int(status), int(k), "compiled", wall), scenario=scenario,
                       title=f"{scenario}: {label} ({names[bad]})")
        raise GantryDiverged(f"axis {names[bad]}: {diverged(res)}", names[bad], res)
    results = {names[i]: assemble(preps[i], lis[i], Outcome(OK, n, "compiled", wall), scenario=scenario,
                                  title=f"{scenario}: {label} ({names[i]})") for i in range(3)}
    crec = {} if contour is None else {"eps_hat": rec[:, 0].copy(), "u_c_x": rec[:, 1].copy(),
                                       "u_c_y": rec[:, 2].copy()}
    return GantryResult(axes=results, path=path, controller=label, scenario=scenario, contour_record=crec,
                        wall_s=wall, frame={"rail_spacing": L, "x_mid": frame.x_mid})
