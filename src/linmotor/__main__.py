"""``python -m linmotor``: the ``linmotor`` command."""

import signal
import sys


def _early(signum, frame):  # noqa: ARG001 - a signal before the command has set its own handlers
    sys.exit(128 + signum)


for _sig in (signal.SIGINT, signal.SIGTERM):
    signal.signal(_sig, _early)

from .cli import main  # noqa: E402

sys.exit(main())
