"""``python -m mbnav.report``: figures and summary.md of a run or a sweep folder.
The command is :mod:`mbnav.cli.report`."""

import sys

if __name__ == "__main__":
    from mbnav.cli.report import main

    sys.exit(main())
