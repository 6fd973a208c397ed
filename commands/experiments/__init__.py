"""The thesis's experiments (Chapter VIII and its open questions), each one function.

Every experiment takes a :class:`~commands.experiments.workspace.Workspace` (the out folder, the
caches of taught trials, learned models and evaluations, the ``--quick`` switch and the
progress line) and returns a result dict with a ``rows`` table of ``(what, thesis, ours)`` and
the figures it wrote; :mod:`commands.experiments.report` turns those into ``report.md`` and
``summary.json``.
"""
