"""The ``grmpn`` command line: :func:`main` dispatches ``grmpn <command>`` to ``torchrl_grmpn.cli.<command>``.

Every command is one thin file here (parse the arguments, call the library, print); the helpers they share
are in :mod:`torchrl_grmpn.cli.common`. ``python -m torchrl_grmpn.cli <command>`` is the same as ``grmpn``.
"""
from torchrl_grmpn.cli.common import command_error, command_parser
from torchrl_grmpn.cli.main import COMMANDS, MAINTAINER_COMMANDS, main

__all__ = ["main", "COMMANDS", "MAINTAINER_COMMANDS", "command_parser", "command_error"]
