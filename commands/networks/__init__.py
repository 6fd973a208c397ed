"""Taught networks shipped with the project: ``office/<operator>/<route>/`` holds the model the
scripted operator's five teach trials of the route learned (``fsm.yaml``, ``exemplar.npz`` and
``learned_on.yaml``, which names the world, the route and the places it goes from and to)."""
