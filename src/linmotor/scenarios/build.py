"""From a validated scenario configuration to the objects the engine runs."""

from __future__ import annotations

from contextlib import contextmanager



from ..plant.actuator import Actuator
from ..control import registry
from ..plant import (CoggingHarmonics, CoggingTable, CurrentLoop, ExternalForce, FlexibleMode, Friction, LuGre, Motor,
                     Plant, SineStep)
from ..reference import InitializationFilter, PointToPoint, Sinusoid
from ..plant.sensors import Encoder
from ..sim import SimOptions
from ..plant.stage import Stage
from ..errors import ScenarioError
from . import schema as S


@contextmanager
def at(source: str, path: str):
    """Re-raise a builder's ValueError with the file and key path in front."""
    try:
        yield
    except ScenarioError:
        raise
    except ValueError as exc:
        raise ScenarioError(f"{source}: {path}: {exc}") from None


def _external(cfg: S.ExternalCfg, scale: float) -> ExternalForce:
    if cfg.amplitude == 0.0 and cfg.step == 0.0:
        return ExternalForce(bias=cfg.bias * scale)
    func = SineStep(amplitude=cfg.amplitude * scale, frequency=cfg.frequency, phase=cfg.phase,
                    step=cfg.step * scale, step_time=cfg.step_time)
    return ExternalForce(bias=cfg.bias * scale, func=func)


def build_plant(cfg: S.PlantCfg, source: str) -> Plant:
    m = cfg.motor
    with at(source, "plant.motor.kf"):
        from .. import validate

        validate.positive("kf", m.kf)
    scale = m.kf if cfg.units == "V" else 1.0  # force units -> N
    with at(source, "plant.motor"):
        from .. import validate

        validate.positive("mass", m.mass)  # before unit scaling, so the message shows the file's value
        validate.nonnegative("viscous", m.viscous)
        viscous = m.viscous * scale
        if m.ke is not None or m.R is not None:
            if m.ke is None or m.R is None:
                raise ValueError("ke and R must be given together (B = kf*ke/R)")
            viscous += Motor.viscous_from_emf(m.kf, m.ke, m.R)
        motor = Motor(mass=m.mass * scale, payload=m.payload, kf=m.kf, viscous=viscous)
    terms = []
    for i, f in enumerate(cfg.forces):
        with at(source, f"plant.forces[{i}] ({f.type})"):
            make = _force_maker(f)
            make(1.0)  # checked with the values as written (before unit scaling), so errors quote the file
            terms.append(make(scale))
    with at(source, "plant.external"):
        ext = _external(cfg.external, scale)
    flex = amp = None
    if cfg.flexible is not None:
        fc = cfg.flexible
        with at(source, "plant.flexible"):
            flex = FlexibleMode(frequency=fc.frequency, damping=fc.damping, load_fraction=fc.load_fraction,
                                sensor=fc.sensor)
    if cfg.amplifier is not None:
        with at(source, "plant.amplifier"):
            amp = CurrentLoop(bandwidth=cfg.amplifier.bandwidth)
    with at(source, "plant"):
        return Plant(motor=motor, forces=tuple(terms), external=ext, x0=cfg.x0, v0=cfg.v0, flexible=flex,
                     amplifier=amp)


def _force_maker(f):
    """``k -> force term`` with every force (not length) value of ``f`` multiplied by ``k``."""
    if isinstance(f, S.CoggingHarmonicsCfg):
        return lambda k: CoggingHarmonics(
            pitch=f.pitch, amplitudes=tuple(a * k for a in f.amplitudes),
            phases=None if f.phases is None else tuple(f.phases),
            harmonics=None if f.harmonics is None else tuple(f.harmonics))
    if isinstance(f, S.CoggingTableCfg):
        return lambda k: CoggingTable(positions=tuple(f.positions), forces=tuple(x * k for x in f.forces),
                                      period=f.period, method=f.method)
    if isinstance(f, S.FrictionCfg):
        return lambda k: Friction(fc=f.fc * k, fs=f.fs * k, vs=f.vs, b=f.b * k, model=f.model, dv=f.dv,
                                  tau_stick=f.tau_stick, v_eps=f.v_eps)
    return lambda k: LuGre(sigma0=f.sigma0 * k, sigma1=f.sigma1 * k, sigma2=f.sigma2 * k, fc=f.fc * k,
                           fs=f.fs * k, vs=f.vs)


def build_reference(cfg, source: str):
    with at(source, f"reference ({cfg.type})"):
        if isinstance(cfg, S.SinusoidCfg):
            ref = Sinusoid(amplitude=cfg.amplitude, omega=cfg.omega, phase=cfg.phase, offset=cfg.offset)
        elif isinstance(cfg, S.CosineCfg):
            ref = Sinusoid.cosine(cfg.amplitude, cfg.omega, cfg.offset)
        else:
            ref = PointToPoint(distance=cfg.distance, v_max=cfg.v_max, a_max=cfg.a_max, j_max=cfg.j_max,
                               start=cfg.start, dwell=cfg.dwell, repeats=cfg.repeats, start_delay=cfg.start_delay)
    if cfg.init_filter is not None:
        with at(source, "reference.init_filter"):
            if len(cfg.init_filter.beta) != 3:
                raise ValueError(f"beta = {cfg.init_filter.beta!r} is invalid: accepted is 3 numbers")
            ref = InitializationFilter(ref, beta=tuple(cfg.init_filter.beta))
    return ref


def build_stage(cfg: S.ScenarioCfg, source: str) -> Stage:
    plant = build_plant(cfg.plant, source)
    e = cfg.encoder
    with at(source, "encoder"):
        enc = Encoder(resolution=e.resolution, noise_std=e.noise_std, seed=e.seed,
                      velocity_cutoff=e.velocity_cutoff, velocity_filter_order=e.velocity_filter_order)
    with at(source, "actuator"):
        act = Actuator(u_max=cfg.actuator.u_max)
    return Stage(plant=plant, encoder=enc, actuator=act)


def build_options(cfg: S.ScenarioCfg, source: str) -> SimOptions:
    s = cfg.sim
    with at(source, "sim"):
        opt = SimOptions(Ts=s.Ts, substeps=s.substeps, delay=s.delay, travel=s.travel)
    for key in ("flexible", "amplifier"):  # the plant's fastest dynamics against Ts and the RK4 step
        d = getattr(cfg.plant, key)
        if d is not None:
            obj = FlexibleMode(**d.model_dump()) if key == "flexible" else CurrentLoop(**d.model_dump())
            with at(source, f"plant.{key}"):
                obj.check_sampling(opt.Ts, opt.Ts / opt.substeps)
    return opt


def load_plugins(cfg: S.ScenarioCfg, source: str, here: str | None) -> None:
    """Import the scenario's ``plugins`` (looked for in ``here``, the file's directory, first)."""
    for i, mod in enumerate(cfg.plugins):
        with at(source, f"plugins[{i}]"):
            registry.load_plugin(mod, here)


def build_controllers(cfg: S.ScenarioCfg, source: str) -> tuple:
    out = []
    seen = set()
    for i, c in enumerate(cfg.controllers):
        if c.name in seen:
            raise ScenarioError(f"{source}: controllers[{i}].name: {c.name!r} appears twice")
        seen.add(c.name)
        with at(source, f"controllers[{i}] ({c.name})"):
            params = dict(c.params)
            params.setdefault("name", c.name)
            out.append(registry.make(c.preset or c.name, **params))
    return tuple(out)
