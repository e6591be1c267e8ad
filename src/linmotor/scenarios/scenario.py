"""A runnable scenario: its stage, reference, controllers, duration, options and windows, built
from a validated configuration (:func:`linmotor.scenarios.loader.load`)."""

from __future__ import annotations

from dataclasses import dataclass

from ..errors import ScenarioError
from ..plant.stage import Stage
from ..sim import Prepared, Result, SimOptions, check, prepare, run
from ..sim.checks import check_reference, check_timing
from . import schema as S
from .build import at


@dataclass(frozen=True)
class Scenario:
    """A runnable scenario (built from a validated configuration)."""

    name: str
    description: str
    paper: str | None
    stage: Stage
    reference: object
    controllers: tuple
    duration: float
    options: SimOptions
    windows: tuple
    config: S.ScenarioCfg

    def controller(self, name: str):
        for c in self.controllers:
            if c.name == name:
                return c
        raise ScenarioError(
            f"controller = {name!r} is invalid for scenario {self.name!r}: accepted is one of "
            + ", ".join(c.name for c in self.controllers)
        )

    def check(self, duration: float | None = None, source: str | None = None) -> None:
        """Raise the ScenarioError (file, key path, value, what is accepted) that running any of
        the controllers for ``duration`` would raise before its first sample; runs nothing."""
        src = source or self.name
        d = self.duration if duration is None else duration
        with at(src, "duration and sim"):
            n = check_timing(self.stage, d, self.options)
        with at(src, "reference"):
            check_reference(self.stage, self.reference, n, self.options)
        for i, w in enumerate(self.windows):
            if w.t1 > d:
                raise ScenarioError(f"{src}: windows[{i}] ({w.name}): t1 = {w.t1!r} s is invalid for a run of "
                                    f"{d!r} s: accepted is a window that ends within the run")
        with at(src, "encoder"):
            self.stage.encoder.check(self.options.Ts)
        entry = {e.name: i for i, e in enumerate(self.config.controllers)}  # its index in the file
        for i, c in enumerate(self.controllers):  # all of them, or those named (run -c NAME)
            with at(src, f"controllers[{entry.get(c.name, i)}] ({c.name})"):
                check(self.stage, c, self.reference, d, self.options, check_grid=False)  # checked above

    def run(self, controller: str, duration: float | None = None, *, title: str | None = None,
            copy_signals: bool = True) -> Result:
        """Simulate one of the scenario's controllers (raises SimulationDiverged on divergence).

        The result carries the scenario's name, its windows (after the reference's own) and
        ``title`` (by default ``"<scenario>: <controller>"``); ``copy_signals`` as for
        :func:`linmotor.sim.run`.
        """
        return self.run_prepared(self.prepare(controller, duration), title=title, copy_signals=copy_signals)

    def prepare(self, controller: str, duration: float | None = None) -> Prepared:
        """The prepared run of one of the scenario's controllers (:func:`linmotor.sim.prepare`)."""
        c = self.controller(controller)
        return prepare(self.stage, c, self.reference, duration or self.duration, self.options)

    def run_prepared(self, prep: Prepared, *, title: str | None = None, copy_signals: bool = True) -> Result:
        """Run a run prepared by :meth:`prepare`, its result labelled as :meth:`run` labels it."""
        name = prep.controller.name
        return run(prep, scenario=self.name, title=f"{self.name}: {name}" if title is None else title,
                   windows=[(w.name, w.t0, w.t1) for w in self.windows], copy_signals=copy_signals)
