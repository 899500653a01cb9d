"""``python -m mbnav.fitness``: the fitness check's command. The command is
:mod:`mbnav.cli.fitness`; the library under it (``fitness``, ``run_cell``) is
:mod:`mbnav.fitness`."""

import sys

if __name__ == "__main__":
    from mbnav.cli.fitness import main

    main(sys.argv[1:])
