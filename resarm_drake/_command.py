"""The ``resarm`` command's entry point (and ``python -m resarm_drake``'s).

Its first act records the signals that come while the command imports (``_early_signals``);
only then come the imports of weight (Drake's, a second or two), and the command itself
(``resarm_drake.cli``).  The package itself imports nothing of weight, so that this runs
before Drake loads.
"""

from __future__ import annotations


def command() -> None:
    from . import _early_signals
    _early_signals.install()
    from . import arms  # noqa: F401  (Drake's import: a signal during it is recorded)
    from .cli import command as run
    run()
