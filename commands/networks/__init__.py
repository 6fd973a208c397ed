"""Taught networks shipped with the project: ``office/<operator>/<route>/`` holds the model the
scripted operator's five teach trials of the route learned (``fsm.yaml``, ``exemplar.npz`` and
``learned_on.yaml``, which names the world, the route and the places it goes from and to).

Each was made with ``ima teach --world office --from A --to B --trials 5 --operator OP`` and
``ima learn DATA --out MODEL --no-report``; the joystick operator's two straight routes
(``lab_to_library``, ``printer_to_elevator``) with ``--segment ruptures``: on a route without a
turn the joystick's drift corrections peak near the threshold segmenter's ``min_omega``, so it
cut some trials into a dozen small turns and others into none, and no two trials agreed.
"""
