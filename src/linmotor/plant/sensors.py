"""Encoder: quantization, optional seeded white noise, velocity by backward difference.

Measurement model at a sample instant t_k (see docs/timing.md)::

    y_k = q * round((x(t_k) + n_k) / q)          (q = resolution; q = 0: no quantization)
    v_k = (y_k - y_{k-1}) / Ts                    (v_0 = 0: no earlier sample)
    v_k <- IIR low-pass of v_k                    (optional; designed with scipy.signal.butter)

``round`` means the encoder's zero is centred so that |y_k - x(t_k)| <= q/2 without noise.
A backward difference of positions is the mean velocity over [t_{k-1}, t_k], i.e. the
velocity at t_k - Ts/2 rather than at t_k.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from ..bounds import LENGTH
from ..components import check_fields, register, spec
from ..kernels import quantize


@register("encoder", "encoder")
@dataclass(frozen=True)
class Encoder:
    """Position sensor and velocity estimate of the digital controller.

    Parameters
    ----------
    resolution : float
        Quantization step q [m], >= 0 (0.5e-6 for the DCARC paper's encoder, 20e-9 for its
        laser interferometer); 0 means an ideal, unquantized sensor.
    noise_std : float
        Standard deviation [m] of white noise added to the position before quantization, >= 0.
    seed : int
        Seed of the noise generator (numpy.random.default_rng); same seed, same result.
    velocity_cutoff : float or None
        Cut-off [Hz] of a Butterworth low-pass on the differenced velocity; None for none.
    velocity_filter_order : int
        Order of that low-pass, >= 1.
    """

    resolution: float = field(default=0.5e-6, metadata=spec("m", ge=0.0, limit=dict(le=LENGTH)))
    noise_std: float = field(default=0.0, metadata=spec("m", ge=0.0, limit=dict(le=LENGTH)))
    seed: int = field(default=0, metadata=spec(integer=True, ge=0))
    velocity_cutoff: float | None = field(default=None, metadata=spec("Hz", gt=0.0))
    # above 8 the Butterworth (b, a) coefficients lose their digits
    velocity_filter_order: int = field(default=1, metadata=spec(integer=True, ge=1, le=8))

    def __post_init__(self):
        # stores the checked ints: numpy's default_rng rejects a float seed such as 1.0
        check_fields(self)

    def noise(self, n: int) -> np.ndarray:
        """The noise sequence [m] for ``n`` samples (a length-1 zero array when noiseless)."""
        if self.noise_std == 0.0:
            return np.zeros(1)
        return np.random.default_rng(self.seed).normal(0.0, self.noise_std, n)

    def check(self, Ts: float) -> None:
        """ValueError if the encoder cannot be sampled at Ts (velocity cut-off at or above Nyquist)."""
        nyq = 0.5 / Ts
        if self.velocity_cutoff is not None and not self.velocity_cutoff < nyq:
            raise ValueError(
                f"velocity_cutoff = {self.velocity_cutoff!r} Hz is invalid at Ts = {Ts!r} s: accepted is a "
                f"cut-off below the Nyquist frequency {nyq:g} Hz"
            )

    def quantized(self, x):
        """``x`` rounded to the encoder's resolution (the quantizer of the loop, in Python)."""
        return quantize.py_func(x, float(self.resolution))

    def velocity_filter(self, Ts: float) -> tuple[np.ndarray, np.ndarray]:
        """IIR coefficients (b, a) of the velocity low-pass at sample time Ts (identity if none)."""
        self.check(Ts)
        if self.velocity_cutoff is None:
            return np.array([1.0]), np.array([1.0])
        from scipy import signal  # slow to import: only when a filter is designed

        b, a = signal.butter(self.velocity_filter_order, self.velocity_cutoff, fs=1.0 / Ts)
        return b / a[0], a / a[0]
