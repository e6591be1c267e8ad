"""Write rigid_reference.npz: short runs of the rigid plant (compiled, python and solve_ivp
backends; Karnopp, smooth and LuGre friction; constant and time-varying external force).

The stored file was written by the code of commit 47568ae, before the flexible mode and the
current-loop lag existed (with the initialization filter's grid evaluation, which changed the
reference by rounding only); tests/test_dynamics.py checks that the rigid plant still gives
bit-identical arrays. Run from the repository root: python tests/data/make_rigid_reference.py
"""

from pathlib import Path

import numpy as np

from linmotor import scenarios
from linmotor.control import PIDFF
from linmotor.plant import ExternalForce, Friction, LuGre, Motor, Plant
from linmotor.reference import Sinusoid
from linmotor.plant.sensors import Encoder
from linmotor.sim import simulate
from linmotor.plant.stage import Stage


def runs():
    out = {}
    sc = scenarios.load("dcarc-case1-set1", {"sim.substeps": 10})  # the stored runs are at 10 substeps
    for name in ("PID", "DCARC1"):
        out[f"case1_{name}"] = sc.run(name, 0.2)
    sc = scenarios.load("padob-case1", {"sim.substeps": 10})
    out["padob_PI-DOB"] = sc.run("PI-DOB", 0.2)
    ref = Sinusoid(0.01, 20.0)
    pid = PIDFF(kp=16000.0, kd=50.0, ki=300000.0, mass_ff=0.1, viscous_ff=0.2)
    motor = Motor(mass=6.9, viscous=13.8, kf=69.0)
    lugre = Plant(motor, (LuGre(sigma0=1e6, sigma1=1000.0, sigma2=0.5, fc=0.1 * 69, fs=0.05 * 69, vs=0.01),))
    enc = Encoder(resolution=1e-7, velocity_cutoff=800.0, velocity_filter_order=2)
    out["lugre_compiled"] = simulate(Stage(lugre, enc), pid, ref, 0.05, substeps=10)
    out["lugre_python"] = simulate(Stage(lugre, enc), pid, ref, 0.02, backend="python", substeps=10)
    smooth = Plant(motor, (Friction(fc=0.1 * 69, model="smooth"),), external=ExternalForce(bias=1.0))
    out["smooth_solve_ivp"] = simulate(Stage(smooth, enc), pid, ref, 0.01, backend="solve_ivp", substeps=10)
    ext = Plant(motor, (Friction(fc=0.1 * 69),), external=ExternalForce(bias=0.5, func=lambda t: 3.0 * np.sin(200 * t)))
    out["extvar_compiled"] = simulate(Stage(ext, enc), pid, ref, 0.05, delay=1, substeps=10)
    return out


def arrays(res) -> dict:
    return {"state": res.state, "y": res.y, "v_meas": res.v_meas, "u_cmd": res.u_cmd, "u": res.u}


if __name__ == "__main__":
    data = {f"{k}/{a}": v for k, r in runs().items() for a, v in arrays(r).items()}
    np.savez_compressed(Path(__file__).with_name("rigid_reference.npz"), **data)
    print(f"wrote {len(data)} arrays")
