"""The rigid plant's interval with its terms written out (plant/rigid_kernel.py) computes the term
table's numbers (plant/kernel.py) bit for bit, and the loop uses it only for the plants it covers."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from linmotor import jit, scenarios
from linmotor.plant import CoggingHarmonics, ExternalForce, Friction, LuGre, Motor, Plant
from linmotor.plant.kernel import N_ANCHOR, N_WORK, rk4_interval
from linmotor.plant.rigid_kernel import rigid_interval, rigid_params
from linmotor.sim.engine import loop_inputs, prepare, run
from linmotor.sim.loop import python_loop

jit.load()

KF = 69.0
COG = CoggingHarmonics(0.05, tuple(np.array([0.02, 0.04, 0.03, 0.006, 0.004]) * KF), (0.3, 1.0, 2.0, 0.7, 1.9))
MOTOR = Motor.from_normalized(0.1, 0.2, kf=KF)
PLANTS = {
    "cogging+coulomb": Plant(MOTOR, (COG, Friction(fc=0.1 * KF))),
    "cogging+stribeck": Plant(MOTOR, (COG, Friction(fc=3.0, fs=2.0, vs=0.02, b=1.5))),
    "cogging": Plant(MOTOR, (COG,)),
    "coulomb": Plant(MOTOR, (Friction(fc=5.0, b=0.5),)),
    "none": Plant(MOTOR, ()),
    "cogging8+stribeck": Plant(MOTOR, (CoggingHarmonics(0.05, tuple(np.linspace(1.0, 0.2, 8)),
                                                        tuple(np.linspace(0.0, 2.0, 8))),
                                       Friction(fc=3.0, fs=1.0, vs=0.01))),
    "cogging+coulomb+bias": Plant(MOTOR, (CoggingHarmonics(0.03, (4.0,)), Friction(fc=2.0)),
                                  external=ExternalForce(bias=-3.0)),
}


def _table_interval(x, v, u, nsub, h, cp, fext):
    s = np.array([x, v])
    work = np.zeros((N_WORK, 2))
    anc = np.zeros((max(cp.ti.shape[0], 1), N_ANCHOR))
    rk4_interval(s, u, fext, 0, nsub, h, cp.ti, cp.pf, work, anc)
    return s[0], s[1]


@pytest.mark.parametrize("name", sorted(PLANTS))
def test_specialized_interval_bit_identical_to_table(name):
    plant = PLANTS[name]
    cp = plant.compile()
    fext = np.array([float(plant.external.bias)])
    rp = rigid_params(cp.ti, cp.pf, fext, cp.n_states)
    assert rp.shape[0] > 0
    rng = np.random.default_rng(3)
    n = 4000
    # positions over many pitches, velocities from sticking (|v| < dv) to 2 m/s (the Taylor
    # series near the anchor and, over a long interval, the libm branch), inputs across +-10 V
    xs = rng.uniform(-0.3, 0.3, n)
    vs = np.where(rng.random(n) < 0.3, rng.uniform(-2e-5, 2e-5, n), rng.uniform(-2.0, 2.0, n))
    us = rng.uniform(-10.0, 10.0, n)
    far = 0
    for i in range(n):
        nsub = (1, 2, 10)[i % 3]
        h = (2e-4 if i % 5 else 2e-3) / nsub
        got = rigid_interval(xs[i], vs[i], us[i], nsub, h, rp)
        want = _table_interval(xs[i], vs[i], us[i], nsub, h, cp, fext)
        assert got == want, (name, i, got, want)
        far += abs(2 * np.pi / 0.05 * vs[i] * h * nsub) >= 0.1
    assert far > 50  # the libm branch was exercised


def test_rigid_params_only_for_the_common_plant():
    def rp(plant, fext=np.zeros(1)):
        cp = plant.compile()
        return rigid_params(cp.ti, cp.pf, fext, cp.n_states).shape[0]

    assert rp(PLANTS["cogging+coulomb"]) > 0
    assert rp(Plant(MOTOR, (LuGre(fc=2.0, sigma0=1e5, sigma1=300.0, sigma2=0.5),))) == 0                  # a bristle state
    assert rp(Plant(MOTOR, (COG, CoggingHarmonics(0.02, (1.0,)), Friction(fc=1.0)))) == 0  # two cogging rows
    assert rp(Plant(MOTOR, (COG, Friction(fc=1.0, model="smooth")))) == 0       # another kind of term
    assert rp(PLANTS["cogging"], np.zeros(9)) == 0                               # a time-varying force
    assert rp(Plant(MOTOR, (CoggingHarmonics(0.05, (1.0,) * 9),))) == 0          # more than 8 harmonics


PAPERS = (("dcarc-case1-set1", "DCARC1"), ("dcarc-case2", "DCARC1-fast"), ("dcarc-case3-v0.002", "PID"),
          ("padob-case1", "PADOB"), ("padob-case2", "PI-DOB"))


@pytest.mark.parametrize("scenario,controller", PAPERS)
def test_papers_scenarios_specialized_loop_bit_identical_to_table_loop(scenario, controller):
    sc = scenarios.load(scenario)
    opt = dataclasses.replace(sc.options, substeps=3)

    def prep():
        return prepare(sc.stage, sc.controller(controller), sc.reference, 0.1, opt)

    p = prep()
    cp = p.cp
    assert rigid_params(cp.ti, cp.pf, p.fext, cp.n_states).shape[0] > 0  # the papers' plants are covered
    a = run(p)
    li = loop_inputs(prep())
    status, k = python_loop(specialize=False)(li.step, li.control, li.plant, li.sensor, li.limits, li.out)
    assert (status, k) == (0, p.n)
    for name, got in (("state", a.state), ("y", a.y), ("u", a.u_cmd), ("ua", a.u)):
        want = {"state": li.out.state[:p.n], "y": li.out.y, "u": li.out.u, "ua": li.out.ua}[name]
        np.testing.assert_array_equal(got, want, err_msg=name)
    np.testing.assert_array_equal(np.column_stack(list(a.signals.values())), li.out.sig)
