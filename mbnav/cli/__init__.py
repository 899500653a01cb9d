"""The commands, each a thin layer over the library: ``run`` (Hydra: :mod:`mbnav.cli.run`),
``report``, ``replay``, ``diagnose`` and ``fitness``, with their one argument parser
(:mod:`mbnav.cli.console`), the one-line error wording (:mod:`mbnav.config.errors`) and the worker
watch (:mod:`mbnav.cli.workers`). ``python -m mbnav.<command>`` runs each one."""
