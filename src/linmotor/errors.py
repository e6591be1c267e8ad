"""The errors a user's input can cause (light to import: the command line catches them)."""


class RunFailed(RuntimeError):
    """A run failed, e.g. diverged or a controller's step raised (exit code 1)."""


class ScenarioError(ValueError):
    """A scenario file or override is wrong; the message names file, key path and value."""
