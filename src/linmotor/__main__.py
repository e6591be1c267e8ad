"""``python -m linmotor``: the ``linmotor`` command."""

import sys

from .cli import main

sys.exit(main())
