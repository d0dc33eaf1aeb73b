"""The ``bumperlab`` command: a thin layer over one API function per command.

Exit status: 0 success, 2 bad input or a usage error (one line on stderr, no
traceback; ``--help`` prints the full help), 1 internal fault, 130
interrupted (SIGINT, Ctrl-C), 143 terminated (SIGTERM); interrupted or
terminated, a command leaves nothing written (its staged output folder is
removed). :mod:`~bumperlab.cli.app` holds the app and the error policy;
each other module registers its commands on it.
"""

from bumperlab.cli import scenes  # noqa: F401  (registers render ... validate: first in the help)
from bumperlab.cli import data  # noqa: F401,I001  (registers stereo-eval, bag-info, decide, replay)
from bumperlab.cli.app import _guard, _usage_exceptions, app, main, usage_error_line

__all__ = ["_guard", "_usage_exceptions", "app", "main", "usage_error_line"]
