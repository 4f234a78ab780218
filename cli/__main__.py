"""``python -m circlesub``: the same command group as the ``circlesub`` script."""

from circlesub.main import main

main()
