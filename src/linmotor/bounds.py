"""The sanity bounds of a scenario's values: beyond them a value is a typo, not a stage.

The components declare them as the ``limit`` of a field (``spec("m", limit=LENGTH_LIMIT)``,
:mod:`linmotor.components`) and the scenario schema puts them in the tables it generates
(:mod:`linmotor.scenarios.schema`); a plugin may use them the same way. They are not numerical
limits: a component's own range (``ge``, ``gt``, ...) says what it accepts as a library object.
This module imports nothing, so that every component can take its bounds from it.
"""

__all__ = ["ACCEL", "FREQUENCY", "LENGTH", "LENGTH_LIMIT", "MAX_HARMONIC", "MAX_MOVE_TIME", "MAX_REPEATS", "MIN_PITCH",
           "SPEED"]

#: positions and lengths [m] a scenario may give: a stage travels metres; beyond 1 km a value is a
#: typo (and a double would still resolve 1e-13 m there, so the bound is not a numerical one)
LENGTH = 1e3
#: speeds [m/s] and accelerations [m/s^2] beyond these are not a linear-motor stage's
SPEED, ACCEL = 1e3, 1e6
#: frequencies [Hz] of a scenario's signals: beyond 1 MHz (100 samples of the fastest loop of 100 MHz) a
#: value is not a disturbance of a stage
FREQUENCY = 1e6
#: the longest single point-to-point move [s] (a day): limits that make a move longer are typos
MAX_MOVE_TIME = 86_400.0
#: the finest magnet pitch [m] a scenario may give: a linear motor's magnets are millimetres to centimetres
#: apart; below a micrometre a pitch is a typo (and a cogging period would be a fraction of an encoder count)
MIN_PITCH = 1e-6
#: the largest cogging harmonic number: a magnet pitch has a few harmonics of any size
MAX_HARMONIC = 1000
#: the most repeats of a point-to-point move (the move table is built for every repeat)
MAX_REPEATS = 100_000
#: the scenario limit of a length field: spec("m", limit=LENGTH_LIMIT)
LENGTH_LIMIT = {"ge": -LENGTH, "le": LENGTH}
