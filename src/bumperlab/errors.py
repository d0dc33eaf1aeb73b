"""One exception base for the package; the CLI maps each class to an exit code.

``InputError`` (and subclasses) means the user's input is bad: the CLI prints
its one-line message and exits with status 2. Anything else is an internal
fault (exit status 1).
"""

from __future__ import annotations


class BumperlabError(Exception):
    """Base of every exception bumperlab raises on purpose."""


class InputError(BumperlabError):
    """Bad input from a user: a file, a key, an image or a point cloud.

    Parameters
    ----------
    message : str
        One line that names the file (when there is one) and what is wrong.
    """


class ScenarioError(InputError):
    """A scenario file that cannot be read or does not validate."""


# A missing, stale, frozen or implausible sensor input is not an exception:
# the bumper turns it into a STOP decision that names the fault
# (bumperlab.bumper.decision.stop_for_faults).
