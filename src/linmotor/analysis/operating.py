"""The operating point of the loop analysis: where the model is linearized and the FRF measured."""

#: default operating velocity [m/s] of the linearization and the measurement: a constant
#: speed far above the friction shape's 1/sf_gain = 1 mm/s (DCARC paper's S_f) and the
#: Karnopp band, so that the Coulomb level is a constant force there
DEFAULT_VELOCITY = 0.05
