"""The errors a user's input can cause (light to import: the command line catches them)."""


class ScenarioError(ValueError):
    """A scenario file or override is wrong; the message names file, key path and value."""
