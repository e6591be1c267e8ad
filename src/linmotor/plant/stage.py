"""A stage: the true plant with its sensor and actuator."""

from __future__ import annotations

from dataclasses import dataclass, field

from .actuator import Actuator
from .plant import Plant
from .sensors import Encoder


@dataclass(frozen=True)
class Stage:
    """What the controller drives and observes: plant, encoder, actuator."""

    plant: Plant
    encoder: Encoder = field(default_factory=Encoder)
    actuator: Actuator = field(default_factory=Actuator)

    def __post_init__(self):
        for name, cls in (("plant", Plant), ("encoder", Encoder), ("actuator", Actuator)):
            if not isinstance(getattr(self, name), cls):
                raise ValueError(f"{name} = {getattr(self, name)!r} is invalid: accepted is a {cls.__name__}")
