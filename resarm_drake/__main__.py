"""``python -m resarm_drake``: the ``resarm`` command."""

from ._command import command

command()
