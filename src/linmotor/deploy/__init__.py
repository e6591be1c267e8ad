"""From a scenario to a controller on a target: the C export, software in the loop with the
exported step, the runtime for hardware in the loop and the cost per step."""
