"""``python -m mbnav.run``: the experiment command. The command is :mod:`mbnav.cli.run`; the
library under it (compose, build_model, run(cfg)) is :mod:`mbnav.experiment`."""

import sys

if __name__ == "__main__":
    from mbnav.cli.run import cli

    sys.exit(cli())
