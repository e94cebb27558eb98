"""``python -m resarm_drake``: the ``resarm`` command."""

import sys

from .cli import main

sys.exit(main())
