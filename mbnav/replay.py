"""``python -m mbnav.replay``: a video of one trial. The command is :mod:`mbnav.cli.replay`."""

import sys

if __name__ == "__main__":
    from mbnav.cli.replay import main

    sys.exit(main())
