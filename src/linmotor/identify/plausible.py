"""Warnings for a log or a map whose numbers do not look like metres and seconds.

The identification takes positions in metres and times in seconds; a log in millimetres or
milliseconds fits just as well and returns numbers off by powers of 1000 (a 2.4 kg mover logged
in mm identifies as 0.0024 kg). These checks compare the data with what a linear-motor stage
can be (docs/identify.md, *Units*):

* stroke: a linear stage travels at most a few metres; positions spanning more than
  :data:`STROKE_MAX` are in another unit than metres;
* position step and noise: a servo's position sensor resolves micrometres or better; a
  quantization step or white noise above :data:`RESOLUTION_MAX` is not one in metres;
* peak speed above :data:`SPEED_MAX` (a linear motor reaches a few m/s);
* sample period: a position loop runs at 200 Hz to 1 MHz; a period outside
  [:data:`TS_MIN`, :data:`TS_MAX`] is not seconds;
* magnet pitch above :data:`PITCH_MAX` (a linear motor's pole pitch is millimetres to centimetres).
"""

from __future__ import annotations

#: the longest stroke [m] of a linear stage (gantries of long-stator motors reach a few metres)
STROKE_MAX = 10.0
#: the coarsest position step or noise [m] of a servo's position sensor (0.1 mm)
RESOLUTION_MAX = 1e-4
#: the fastest linear-motor speed [m/s]
SPEED_MAX = 20.0
#: sample periods [s] of a digital position loop: 1 MHz .. 200 Hz
TS_MIN, TS_MAX = 1e-6, 5e-3
#: the longest magnet pitch [m]
PITCH_MAX = 0.5

_HINT = "check that positions are in metres and times in seconds (a log in mm or ms gives estimates off by 1000s)"


def motion_warnings(Ts: float, position_range: tuple, speed_peak: float, noise: float,
                    quantum: float | None) -> list[str]:
    """Words for each quantity of a motion log that is implausible in metres and seconds."""
    out = []
    span = float(position_range[1] - position_range[0])
    if span > STROKE_MAX:
        out.append(f"the positions span {span:.4g} m, more than a linear stage's stroke (<= {STROKE_MAX:g} m): "
                   + _HINT)
    if quantum is not None and quantum > RESOLUTION_MAX:
        out.append(f"the position step is {quantum:.4g} m, coarser than a servo's position sensor "
                   f"(<= {RESOLUTION_MAX:g} m): " + _HINT)
    elif noise > RESOLUTION_MAX:
        out.append(f"the position noise is {noise:.4g} m RMS, more than a servo's position sensor "
                   f"(<= {RESOLUTION_MAX:g} m): " + _HINT)
    if speed_peak > SPEED_MAX:
        out.append(f"the peak speed is {speed_peak:.4g} m/s, faster than a linear motor (<= {SPEED_MAX:g} m/s): "
                   + _HINT)
    if not TS_MIN <= Ts <= TS_MAX:
        out.append(f"the sample period is {Ts:.4g} s ({1 / Ts:.4g} Hz), outside a position loop's "
                   f"{TS_MIN:g} .. {TS_MAX:g} s: " + _HINT)
    return out


def map_warnings(position_range: tuple, pitch: float) -> list[str]:
    """Words for a blocked-force map whose positions or pitch are implausible in metres."""
    out = []
    span = float(position_range[1] - position_range[0])
    if span > STROKE_MAX:
        out.append(f"the map's positions span {span:.4g} m, more than a linear stage's stroke "
                   f"(<= {STROKE_MAX:g} m): check that positions are in metres (a map in mm gives a pitch 1000 "
                   "times too long)")
    if pitch > PITCH_MAX:
        out.append(f"the pitch is {pitch:.4g} m, longer than a linear motor's magnet pitch (<= {PITCH_MAX:g} m): "
                   "check that positions are in metres (a map in mm gives a pitch 1000 times too long)")
    return out
