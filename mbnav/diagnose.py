"""``python -m mbnav.diagnose``: rotational familiarity at the route's poses.
The command is :mod:`mbnav.cli.diagnose`."""

import sys

if __name__ == "__main__":
    from mbnav.cli.diagnose import main

    main(sys.argv[1:])
