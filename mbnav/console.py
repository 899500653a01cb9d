"""Console scripts that need more than the module's own ``main`` (see ``[project.scripts]``).

``mbnav-run``, ``mbnav-report`` and ``mbnav-replay`` point straight at ``mbnav.run:cli``,
``mbnav.report:main`` and ``mbnav.replay:main``; ``python -m mbnav.<name>`` runs the same code.
"""

from __future__ import annotations


def fitness(argv: list[str] | None = None) -> int:
    """``mbnav-fitness``: ``python -m mbnav.fitness``, exit status 0 (its ``main`` returns a table).
    """
    from mbnav.fitness.__main__ import main

    main(argv)
    return 0
