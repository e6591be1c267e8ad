"""The ``linmotor`` command's entry: ``python -m linmotor`` and the installed console script
(``linmotor = "linmotor.__main__:main"``) both start here, so that a Ctrl-C or SIGTERM while the
command is still importing gets the same one line and exit code as later."""

import os
import signal
import sys


def _early(signum, frame):  # noqa: ARG001 - a signal before the command has set its own handlers
    """Ctrl-C or SIGTERM while the command is still importing: nothing has been written yet; the
    same one line and exit code as later (the interpreter is left at once)."""
    what = "interrupted" if signum == signal.SIGINT else f"terminated by signal {signum}"
    try:
        os.write(2, f"linmotor: error: {what}; nothing half-written was left\n".encode())
    except OSError:
        pass
    os._exit(128 + signum)


for _sig in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP):
    signal.signal(_sig, _early)

if __name__ == "__main__" and sys.path and sys.path[0] in ("", os.getcwd()):
    # python -m puts the working directory first on the path, where a user's json.py or control.py would
    # replace the library of that name; the console script does not (plugins are found beside their file)
    del sys.path[0]


def main() -> int:
    """Run the command (the handlers above hold until it sets its own); the exit code."""
    from .cli import main as cli_main

    try:
        code = cli_main()
    except KeyboardInterrupt:  # a second Ctrl-C while the first one was being reported
        code = 130
    for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP):  # finished: its exit code stands while
        signal.signal(sig, signal.SIG_IGN)                         # the interpreter shuts down
    return code


if __name__ == "__main__":
    sys.exit(main())
