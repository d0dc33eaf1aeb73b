"""``python -m bumperlab.cli``: the ``bumperlab`` command."""

from bumperlab.cli import main

main()
