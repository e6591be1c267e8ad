"""Status codes of the loop (shared by the compiled loop and the engine)."""

OK, NONFINITE_STATE, TRAVEL, NONFINITE_INPUT = 0, 1, 2, 3
