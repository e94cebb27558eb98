"""``python -m resarm_drake``: the ``resarm`` command."""

from .cli import command

command()
