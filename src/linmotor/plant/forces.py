"""Force terms acting on the mover: cogging (detent), friction and external forces.

Every term is a frozen description. Cogging and friction terms are *resisting* forces:
the plant subtracts them, ``M x'' = kf u - B x' - sum(F_term) + F_ext``, which is the sign
convention of both papers (DCARC eq (1): ``M x'' = u - F``; PADOB eq (1): ``- F_det - F_fric``).
:class:`ExternalForce` is an applied force and is added.

Each term is registered (:mod:`linmotor.components`): its fields' units, ranges and which of them
are forces are declared once, in the field metadata, and the scenario schema and builder are derived
from that. Each term encodes itself for the compiled plant kernel (:mod:`linmotor.plant.kernel`) as
a kernel code (from :data:`linmotor.plant.codes.KERNEL_CODES`), a float parameter vector laid out by
the term's :class:`~linmotor.layout.Layout` and a number of internal states (LuGre has one bristle
state). A new force law is a :class:`ForceLaw`: its own compiled force function, called by the
kernel (see docs/architecture.md, "How to add a force term").
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from .. import validate as V
from ..bounds import FREQUENCY, LENGTH, MAX_HARMONIC, MIN_PITCH
from ..components import base_of, check_fields, register, spec
from ..layout import Block, Layout
from .codes import code

# term type codes of the compiled kernel (one table: linmotor.plant.codes.KERNEL_CODES)
HARMONIC, TABLE, SMOOTH_FRICTION, LUGRE, KARNOPP = (code(n) for n in ("harmonic", "table", "smooth_friction", "lugre",
                                                                      "karnopp"))
#: a registered term's own force function (ForceLaw)
LAW = code("law")
#: the force-term codes the compiled kernel has a branch for
FORCE_CODES = frozenset((HARMONIC, TABLE, SMOOTH_FRICTION, LUGRE, KARNOPP, LAW))

# the kernel's parameter layout of each term (pf[o + H.w] ...; the data blocks start at their index)
HARMONICS = Layout("CoggingHarmonicsParams", "w", "n", Block("ab"), header=False)  # ab: a_1, b_1, a_2, ...
TABLE_PARAMS = Layout("CoggingTableParams", "x0", "period", "n", Block("data"), header=False)  # knots, coeffs
#: one harmonic of ``ab``: a_h sin(h w x) + b_h cos(h w x)
HARMONIC_PAIR = Layout("HarmonicPair", "a", "b")
#: one interval of a table's ``data`` after its knots: c0 + c1 d + c2 d^2 + c3 d^3
CUBIC = Layout("CubicSegment", "c0", "c1", "c2", "c3")
SMOOTH = Layout("SmoothFrictionParams", "fc", "fs", "vs", "b", "v_eps")
KARNOPP_PARAMS = Layout("KarnoppParams", "fc", "fs", "vs", "b", "dv", "tau_stick")
LUGRE_PARAMS = Layout("LuGreParams", "sigma0", "sigma1", "sigma2", "fc", "fs", "vs")
#: a ForceLaw's row: the address of its compiled force function, then its own layout's slots
LAW_PARAMS = Layout("ForceLawParams", "address", Block("params"), header=False)


@base_of("force", "a force term")
class ForceTerm:
    """Base class of resisting force terms (every registered ``"force"`` is one).

    The registry calls :meth:`check_declaration` when a subclass is registered and :meth:`built`
    when a scenario builds a term.
    """

    n_states = 0

    @classmethod
    def check_declaration(cls) -> None:
        """ValueError if the class cannot be run as declared (called by ``register``)."""

    def built(self) -> None:
        """Called when a scenario has built the term (before the run)."""

    def slope(self, velocity: float) -> float | None:
        """dF/dv [N/(m/s)] in steady sliding at ``velocity`` [m/s]: how the term enters the loop
        analysis's linear plant. None: the term has no such slope (the analysis names it as left out)."""
        return None

    def position_harmonics(self) -> tuple:
        """``(h, period)`` pairs of a force periodic in position: at a constant speed ``v`` it puts a
        line at ``v h / period`` [Hz] in the loop's spectra (the analysis marks them). None here."""
        return ()

    def encode(self) -> tuple[int, np.ndarray]:  # pragma: no cover - abstract
        raise NotImplementedError

    def initial_state(self) -> np.ndarray:
        return np.zeros(self.n_states)


def central_slope(f: Callable[[float], float], velocity: float) -> float:
    """``(f(v + h) - f(v - h)) / 2h`` with ``h = 1e-6 max(|v|, 1e-3)``: the slope of a force curve."""
    v = float(velocity)
    h = 1e-6 * max(abs(v), 1e-3)
    return (f(v + h) - f(v - h)) / (2 * h)


#: the signature of a ForceLaw's force function: ``law(x, v, p) -> F`` with x [m], v [m/s] and
#: ``p`` a raw pointer to the term's parameters (``p[L.k]`` with ``L`` its layout's ``at``; a
#: pointer has no length: no ``len(p)``, slicing or ``block``)
LAW_SIGNATURE = "float64(float64, float64, CPointer(float64))"
_LAWS: dict = {}


def _jit_law(jit, py):
    """``py`` compiled for :data:`LAW_SIGNATURE` (numpy's error model: 1/0 is inf, 0/0 nan), by
    ``jit.njit`` (numba's, after ``jit.load()``)."""
    try:
        return jit.njit(LAW_SIGNATURE, error_model="numpy", cache=True)(py)
    except RuntimeError as exc:  # no file to cache beside (a law defined interactively)
        if "cannot cache" not in str(exc):
            raise
    return jit.njit(LAW_SIGNATURE, error_model="numpy")(py)


def compile_law(fn):
    """``fn`` compiled as a C function of :data:`LAW_SIGNATURE` that returns nan where ``fn`` raises
    (numba cannot pass an exception out of a C function); ValueError with numba's reason if ``fn``
    does not compile. Imports numba."""
    py = getattr(fn, "py_func", fn)
    if py not in _LAWS:
        from .. import jit

        jit.load()
        import numba

        from .law_call import reason

        try:
            law = _jit_law(jit, py)
        except Exception as exc:  # noqa: BLE001 - a user's function that does not compile is bad input
            raise ValueError(f"force law {py.__module__}.{py.__qualname__} does not compile as law(x, v, p) -> "
                             f"float: {reason(exc)}") from None

        def guarded(x, v, p):
            try:
                return law(x, v, p)
            except Exception:  # noqa: BLE001 - a raising law gives nan: the run stops as diverged
                return np.nan

        _LAWS[py] = numba.cfunc(LAW_SIGNATURE, error_model="numpy")(guarded)
    return _LAWS[py]


def law_address(fn) -> int:
    """The address of ``fn`` compiled by :func:`compile_law` (imports numba)."""
    py = getattr(fn, "py_func", fn)
    address = compile_law(fn).address
    if float(address) != address:  # the kernel reads it from the float parameter vector
        raise ValueError(f"force law {py.__qualname__!r}: address {address:#x} is not exact as a float")
    return address


class ForceLaw(ForceTerm):
    """A resisting force term with its own compiled force function (a plugin's new force law).

    A subclass is a frozen dataclass that declares

    * ``layout``: a :class:`~linmotor.layout.Layout` of scalar slots, each the name of a field
      (or override :meth:`params`);
    * ``law``: a static method ``law(x, v, p) -> F`` [N], written in the subset of Python numba
      compiles, reading its parameters as ``p[P.k]`` (``P = layout.at``).

    The kernel subtracts ``F`` like any other resisting term (so ``F = k (x - x0)`` is a spring
    pulling towards ``x0``). The function is compiled as a C function (:func:`compile_law`) when a
    scenario builds the term or the plant is compiled, and the kernel calls it
    through its address: built-in terms are not affected. ``p`` is a raw pointer: index it with the
    layout's slots only. A law that raises, or divides by zero, returns nan, and the run stops as
    diverged naming the term. A law has no internal states.
    """

    layout: Layout
    law: Callable

    @classmethod
    def check_declaration(cls) -> None:
        """A layout of scalar slots, a static ``law(x, v, p)`` and a value for every slot."""
        lay = getattr(cls, "layout", None)
        if not isinstance(lay, Layout) or lay.blocks:
            raise ValueError(f"{cls.__name__}.layout = {lay!r} is invalid: accepted is a linmotor.layout.Layout of "
                             "scalar slots")
        law = cls.__dict__.get("law")
        if not isinstance(law, staticmethod) and not callable(getattr(law, "py_func", None)):
            raise ValueError(f"{cls.__name__}.law is invalid: accepted is a @staticmethod law(x, v, p) -> float")
        if cls.params is ForceLaw.params:  # the slots are read from the fields of the same names
            names = [f.name for f in dataclasses.fields(cls)]
            for slot in lay.scalars:
                if slot not in names:
                    raise ValueError(f"{cls.__name__}.layout slot {slot!r} is not a field of {cls.__name__}: accepted "
                                     f"are slots named as its fields ({', '.join(names)}), or a params() method "
                                     "that gives every slot its value")

    def built(self) -> None:
        """Compiles the law (imports numba): a law that does not compile is an error of the scenario
        table that names the term."""
        compile_law(type(self).law)

    def slope(self, velocity: float) -> float | None:
        """The central difference of ``law(0, v, p)`` at ``velocity`` (override it for a law with a
        step at that velocity, such as a Coulomb level at 0, or to say it has none: None)."""
        return central_slope(lambda w: float(self.force(0.0, w)), velocity)

    def params(self) -> dict:
        """The values of the layout's slots (by default the fields of the same names)."""
        return {n: getattr(self, n) for n in self.layout.scalars}

    def encode(self):
        p = self.layout.pack(**self.params())
        return LAW, LAW_PARAMS.pack(address=float(law_address(type(self).law)), params=p)

    def force(self, x, v=None):
        """Force [N] at positions ``x`` and velocities ``v`` (evaluated in Python, vectorized)."""
        x = np.asarray(x, dtype=float)
        v = np.zeros_like(x) if v is None else np.broadcast_to(np.asarray(v, dtype=float), x.shape)
        law = getattr(type(self).law, "py_func", type(self).law)
        p = self.layout.pack(**self.params())
        return np.array([law(a, b, p) for a, b in zip(x.ravel(), v.ravel())]).reshape(x.shape)


@register("force", "cogging_harmonics")
@dataclass(frozen=True)
class CoggingHarmonics(ForceTerm):
    """Cogging (detent) force as a harmonic series of the position.

    ``F(x) = sum_i A_i sin(2 pi h_i x / pitch + phi_i)``.

    Parameters
    ----------
    pitch : float
        Magnet pitch P [m] (the fundamental spatial period), > 0.
    amplitudes : sequence of float
        Amplitudes A_i [N], one per harmonic.
    phases : sequence of float, optional
        Phases phi_i [rad]; zeros by default.
    harmonics : sequence of int, optional
        Harmonic numbers h_i; 1, 2, ..., n by default.
    """

    pitch: float = field(metadata=spec("m", gt=0.0, limit=dict(ge=MIN_PITCH, le=LENGTH)))
    amplitudes: tuple = field(metadata=spec("N", item=float, force=True))
    phases: tuple | None = field(default=None, metadata=spec("rad", item=float))
    harmonics: tuple | None = field(default=None, metadata=spec(item=int, item_limit=dict(ge=1, le=MAX_HARMONIC)))

    def __post_init__(self):
        V.positive("pitch", self.pitch)
        amp = V.finite_array("amplitudes", self.amplitudes)
        n = amp.shape[0]
        if n == 0:
            raise ValueError("amplitudes = [] is invalid: accepted is at least one harmonic")
        ph = np.zeros(n) if self.phases is None else V.finite_array("phases", self.phases, length=n)
        if self.harmonics is None:
            hs = np.arange(1, n + 1)
        else:
            hs = np.asarray(self.harmonics)
            if hs.shape != (n,) or not all(float(h).is_integer() and h >= 1 for h in hs):
                raise ValueError(
                    f"harmonics = {self.harmonics!r} is invalid: accepted is {n} integers >= 1"
                )
            hs = hs.astype(int)
        object.__setattr__(self, "amplitudes", tuple(float(a) for a in amp))
        object.__setattr__(self, "phases", tuple(float(p) for p in ph))
        object.__setattr__(self, "harmonics", tuple(int(h) for h in hs))

    def slope(self, velocity: float) -> float:
        """0: the force depends on the position only."""
        return 0.0

    def position_harmonics(self) -> tuple:
        return tuple((h, self.pitch) for h in self.harmonics)

    def force(self, x, v=None):
        """Force [N] at positions ``x`` (vectorized)."""
        x = np.asarray(x, dtype=float)
        w = 2 * np.pi / self.pitch
        return sum(a * np.sin(h * w * x + p) for a, p, h in zip(self.amplitudes, self.phases, self.harmonics))

    def encode(self):
        # kernel layout: [w, hmax, a_1, b_1, ..., a_hmax, b_hmax] with
        # A sin(hwx + phi) = a sin(hwx) + b cos(hwx), a = A cos phi, b = A sin phi;
        # the kernel generates sin/cos of h*w*x by angle addition from sin/cos of w*x.
        hmax = max(self.harmonics)
        ab = np.zeros((hmax, 2))
        for a, p, h in zip(self.amplitudes, self.phases, self.harmonics):
            ab[h - 1, 0] += a * np.cos(p)
            ab[h - 1, 1] += a * np.sin(p)
        return HARMONIC, HARMONICS.pack(w=2 * np.pi / self.pitch, n=hmax, ab=ab.ravel())


@register("force", "cogging_table")
@dataclass(frozen=True)
class CoggingTable(ForceTerm):
    """Cogging force from a measured table, periodic in position and interpolated.

    Parameters
    ----------
    positions : sequence of float
        Strictly increasing positions [m] of the measurements.
    forces : sequence of float
        Measured force [N] at each position.
    period : float, optional
        Spatial period [m]; by default the table spans one period and its last point
        repeats the first (``positions[-1] - positions[0]``).
    method : {'cubic', 'linear'}
        Periodic cubic spline (smooth force, default) or linear interpolation.
    """

    positions: tuple = field(metadata=spec("m", item=float))
    forces: tuple = field(metadata=spec("N", item=float, force=True))
    period: float | None = field(default=None, metadata=spec("m", gt=0.0))
    method: str = field(default="cubic", metadata=spec(choices=("cubic", "linear")))

    def __post_init__(self):
        xp = V.finite_array("positions", self.positions)
        fp = V.finite_array("forces", self.forces, length=xp.shape[0])
        if xp.shape[0] < 3:
            raise ValueError(f"positions = {self.positions!r} is invalid: accepted is at least 3 points")
        if np.any(np.diff(xp) <= 0):
            i = int(np.argmax(np.diff(xp) <= 0))
            raise ValueError(
                f"positions = {self.positions!r} is invalid: accepted is strictly increasing "
                f"positions (positions[{i + 1}] = {xp[i + 1]!r} <= positions[{i}] = {xp[i]!r})"
            )
        V.choice("method", self.method, ("cubic", "linear"))
        if self.period is None:
            per = xp[-1] - xp[0]
            if not np.isclose(fp[-1], fp[0], rtol=1e-9, atol=1e-12 * max(1.0, np.max(np.abs(fp)))):
                raise ValueError(
                    f"forces = {self.forces!r} is invalid: without a period the table must span one "
                    f"period, so forces[-1] must equal forces[0] (got {fp[-1]!r} and {fp[0]!r})"
                )
            xs, fs = xp, fp.copy()
            fs[-1] = fs[0]
        else:
            per = V.positive("period", self.period)
            if xp[-1] - xp[0] >= per:
                raise ValueError(
                    f"period = {self.period!r} is invalid: accepted is a period longer than the "
                    f"table's span {xp[-1] - xp[0]!r} (give one period of points without repeating the first)"
                )
            xs, fs = np.append(xp, xp[0] + per), np.append(fp, fp[0])
        object.__setattr__(self, "positions", tuple(float(a) for a in xp))
        object.__setattr__(self, "forces", tuple(float(a) for a in fp))
        object.__setattr__(self, "_knots", (xs, fs, float(per)))

    def _coefficients(self) -> np.ndarray:
        """Per-interval polynomial coefficients c0..c3 in powers of (x - x_i)."""
        xs, fs, _ = self._knots
        if self.method == "cubic":
            from scipy.interpolate import CubicSpline

            c = CubicSpline(xs, fs, bc_type="periodic").c  # shape (4, n): c[0] * dx^3 ...
            return np.column_stack((c[3], c[2], c[1], c[0]))
        slope = np.diff(fs) / np.diff(xs)
        return np.column_stack((fs[:-1], slope, np.zeros_like(slope), np.zeros_like(slope)))

    def slope(self, velocity: float) -> float:
        """0: the force depends on the position only."""
        return 0.0

    def force(self, x, v=None):
        """Force [N] at positions ``x`` (vectorized)."""
        xs, _, per = self._knots
        x = np.asarray(x, dtype=float)
        xr = xs[0] + np.mod(x - xs[0], per)
        i = np.clip(np.searchsorted(xs, xr, side="right") - 1, 0, len(xs) - 2)
        c = self._coefficients()[i]
        d = xr - xs[i]
        return c[..., 0] + d * (c[..., 1] + d * (c[..., 2] + d * c[..., 3]))

    def encode(self):
        # kernel layout: [x0, period, n, knots(n+1), coeffs(n*4)]
        xs, _, per = self._knots
        n = len(xs) - 1
        return TABLE, TABLE_PARAMS.pack(x0=xs[0], period=per, n=n, data=np.concatenate((xs, self._coefficients().ravel())))


def _stribeck(v, fc, fs, vs, b):
    v = np.asarray(v, dtype=float)
    return fc + fs * np.exp(-((v / vs) ** 2)) + b * np.abs(v)


@register("force", "friction")
@dataclass(frozen=True)
class Friction(ForceTerm):
    """Static friction with the Stribeck form of the PADOB paper.

    ``F(v) = (fc + fs * exp(-(v/vs)^2) + b*|v|) * sgn(v)``. Pure Coulomb friction is
    ``Friction(fc=...)``.

    The discontinuous sign is treated in one of two documented ways:

    ``model='karnopp'`` (default)
        Karnopp stick-slip: for ``|v| > dv`` the force is the Stribeck form above. Inside
        the zero-velocity band ``|v| <= dv`` the mover sticks: friction balances the net
        applied force up to the break-away level ``fc + fs`` and, in addition, relaxes the
        residual band velocity to zero with time constant ``tau_stick`` (so a stuck mover
        does not creep). Keep ``dv`` below the slowest motion of interest.
    ``model='smooth'``
        ``sgn(v)`` replaced by ``tanh(v / v_eps)``: continuous, steep for small ``v_eps``.
        The viscous part ``b*|v|*sgn(v) = b*v`` is smooth already and is kept as ``b*v``
        (so the force is infinitely differentiable and RK4 keeps its fourth order).

    Parameters
    ----------
    fc : float
        Coulomb level [N], >= 0.
    fs : float
        Stribeck excess [N], >= 0 (break-away force is ``fc + fs``).
    vs : float
        Stribeck velocity [m/s], > 0.
    b : float
        Coefficient of the ``b*|v|*sgn(v)`` term [N/(m/s)], >= 0.
    model : {'karnopp', 'smooth'}
    dv : float
        Karnopp zero-velocity band [m/s], > 0.
    tau_stick : float
        Karnopp stick relaxation time constant [s], > 0.
    v_eps : float
        Smoothing velocity of the 'smooth' model [m/s], > 0.
    """

    fc: float = field(metadata=spec("N", ge=0.0, force=True))
    fs: float = field(default=0.0, metadata=spec("N", ge=0.0, force=True))
    vs: float = field(default=0.1, metadata=spec("m/s", gt=0.0))
    b: float = field(default=0.0, metadata=spec("N/(m/s)", ge=0.0, force=True))
    model: str = field(default="karnopp", metadata=spec(choices=("karnopp", "smooth")))
    dv: float = field(default=1e-5, metadata=spec("m/s", gt=0.0))
    tau_stick: float = field(default=1e-4, metadata=spec("s", gt=0.0))
    v_eps: float = field(default=1e-4, metadata=spec("m/s", gt=0.0))

    def __post_init__(self):
        check_fields(self)

    def force(self, x, v):
        """Slip friction force [N] at velocities ``v`` (vectorized; sticking not modelled here)."""
        v = np.asarray(v, dtype=float)
        if self.model == "smooth":  # b |v| sgn(v) = b v needs no smoothing
            return _stribeck(v, self.fc, self.fs, self.vs, 0.0) * np.tanh(v / self.v_eps) + self.b * v
        return _stribeck(v, self.fc, self.fs, self.vs, self.b) * np.sign(v)

    def slope(self, velocity: float) -> float:
        """The slip force's slope (the viscous ``b`` alone at rest, where the Coulomb level steps)."""
        if float(velocity) == 0.0:
            return float(self.b)
        return central_slope(lambda w: float(self.force(0.0, w)), velocity)

    def encode(self):
        if self.model == "smooth":
            return SMOOTH_FRICTION, SMOOTH.pack(fc=self.fc, fs=self.fs, vs=self.vs, b=self.b, v_eps=self.v_eps)
        return KARNOPP, KARNOPP_PARAMS.pack(fc=self.fc, fs=self.fs, vs=self.vs, b=self.b, dv=self.dv,
                                            tau_stick=self.tau_stick)


@register("force", "lugre")
@dataclass(frozen=True)
class LuGre(ForceTerm):
    """LuGre dynamic friction (Canudas de Wit et al., 1995), bristle state integrated with the plant.

    ``z' = v - |v| z / g(v)``, ``g(v) = (fc + fs exp(-(v/vs)^2)) / sigma0``,
    ``F = sigma0 z + sigma1 z' + sigma2 v``.

    Parameters
    ----------
    sigma0 : float
        Bristle stiffness [N/m], > 0.
    sigma1 : float
        Bristle damping [N/(m/s)], >= 0.
    sigma2 : float
        Viscous coefficient [N/(m/s)], >= 0.
    fc, fs, vs : float
        Coulomb level [N] > 0, Stribeck excess [N] >= 0, Stribeck velocity [m/s] > 0.
    """

    sigma0: float = field(metadata=spec("N/m", gt=0.0, force=True))
    sigma1: float = field(metadata=spec("N/(m/s)", ge=0.0, force=True))
    sigma2: float = field(metadata=spec("N/(m/s)", ge=0.0, force=True))
    fc: float = field(metadata=spec("N", gt=0.0, force=True))
    fs: float = field(default=0.0, metadata=spec("N", ge=0.0, force=True))
    vs: float = field(default=0.01, metadata=spec("m/s", gt=0.0))
    n_states = 1

    def __post_init__(self):
        check_fields(self)

    def slope(self, velocity: float) -> float:
        """The steady-state force's slope, ``z = g(v) sgn(v)``: ``F = g sigma0 sgn(v) + sigma2 v``
        (``sigma2`` alone at rest, where the Coulomb level steps)."""
        if float(velocity) == 0.0:
            return float(self.sigma2)
        return central_slope(lambda w: float(np.sign(w) * (self.fc + self.fs * np.exp(-(w / self.vs) ** 2))
                                             + self.sigma2 * w), velocity)

    def encode(self):
        return LUGRE, LUGRE_PARAMS.pack(sigma0=self.sigma0, sigma1=self.sigma1, sigma2=self.sigma2, fc=self.fc,
                                        fs=self.fs, vs=self.vs)


@dataclass(frozen=True)
class SineStep:
    """``amplitude sin(2 pi frequency t + phase) + step (t >= step_time)`` [N], a picklable f(t)."""

    amplitude: float = 0.0
    frequency: float = 0.0
    phase: float = 0.0
    step: float = 0.0
    step_time: float = 0.0

    def __post_init__(self):
        for n in ("amplitude", "phase", "step", "step_time"):
            V.finite(n, getattr(self, n))
        V.nonnegative("frequency", self.frequency)

    def __call__(self, t):
        t = np.asarray(t, float)
        return self.amplitude * np.sin(2 * np.pi * self.frequency * t + self.phase) + self.step * (t >= self.step_time)


def _external(bias=0.0, amplitude=0.0, frequency=0.0, phase=0.0, step=0.0, step_time=0.0) -> "ExternalForce":
    if amplitude == 0.0 and step == 0.0:
        return ExternalForce(bias=bias)
    return ExternalForce(bias=bias, func=SineStep(amplitude=amplitude, frequency=frequency, phase=phase, step=step,
                                                  step_time=step_time))


@register("external", "external", factory=_external)
@dataclass(frozen=True)
class ExternalTable:
    """A scenario's applied force: ``bias + amplitude sin(2 pi frequency t + phase) + step (t >= step_time)``."""

    bias: float = field(default=0.0, metadata=spec("N", force=True))
    amplitude: float = field(default=0.0, metadata=spec("N", force=True))
    frequency: float = field(default=0.0, metadata=spec("Hz", ge=0.0, limit=dict(ge=0.0, le=FREQUENCY)))
    phase: float = field(default=0.0, metadata=spec("rad"))
    step: float = field(default=0.0, metadata=spec("N", force=True))
    step_time: float = field(default=0.0, metadata=spec("s", limit=dict(ge=0.0)))


@dataclass(frozen=True)
class ExternalForce:
    """Applied external force [N] acting in +x: a constant bias plus a function of time.

    ``func`` takes an array of times [s] and returns the force [N] at each (vectorized);
    the engine samples it on its integration grid before the run.
    """

    bias: float = 0.0
    func: Callable | None = field(default=None, compare=False)

    def __post_init__(self):
        V.finite("bias", self.bias)
        if self.func is not None and not callable(self.func):
            raise ValueError(f"func = {self.func!r} is invalid: accepted is a callable f(t) or None")

    def sample(self, t: np.ndarray) -> np.ndarray:
        """Force at times ``t`` (array); checks the function's output."""
        f = np.full(t.shape, float(self.bias))
        if self.func is not None:
            g = np.asarray(self.func(t), dtype=float)
            if g.shape != t.shape:
                g = np.broadcast_to(g, t.shape) if g.ndim == 0 else np.array([self.func(ti) for ti in t], float)
            if not np.all(np.isfinite(g)):
                i = int(np.argmax(~np.isfinite(g)))
                raise ValueError(
                    f"external force func returned {g[i]!r} at t = {t[i]!r} s: accepted is a finite force"
                )
            f = f + g
        return f

    @property
    def time_varying(self) -> bool:
        return self.func is not None
