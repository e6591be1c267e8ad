"""Scenario texts shared by tests: the README's own stage (a 3 kg stage, SI units)."""

README_STAGE = """
name = "my-stage"
duration = 1.0
[sim]
Ts = 1e-4
[plant]
motor = { mass = 3.0, viscous = 8.0, payload = 1.5, kf = 20.0 }
forces = [{ type = "friction", fc = 6.0, fs = 3.0, vs = 0.005 }]
external = { bias = 2.0, amplitude = 0.5, frequency = 3.0 }
[encoder]
resolution = 0.1e-6
velocity_cutoff = 1500.0
[actuator]
u_max = 10.0
[reference]
type = "sinusoid"
amplitude = 0.05
omega = 6.0
[[controllers]]
name = "PID"
params = { kp = 36000.0, kd = 112.0, ki = 675000.0 }
"""
