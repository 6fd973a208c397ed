"""The network experiment's parts that need no simulator: errands drawn 2-5 legs away and the
same for a seed, every place on the floor's drawing, the report's tables from a summary."""

from __future__ import annotations

import xml.etree.ElementTree as ET

from commands.experiments.network import MAX_LEGS, MIN_LEGS, draw_errands, network_svg, report
from commands.go import resolve_network
from commands.harness.errand import place_positions
from sequencer.network.network_file import read_network
from sims.world_file import load_world


def test_errands_are_two_to_five_legs_and_seeded():
    net = read_network(resolve_network("office"))
    errands = draw_errands(net, 12, seed=3)
    assert errands == draw_errands(net, 12, seed=3)
    assert errands != draw_errands(net, 12, seed=4)
    for e in errands:
        assert MIN_LEGS <= len(e.legs(net)) <= MAX_LEGS
        assert 0.0 <= e.distance <= 0.8 * net.route(e.at).length


def test_places_are_where_the_routes_end_and_drawn():
    net = read_network(resolve_network("office"))
    world = load_world("office")
    places = place_positions(net, world)
    assert places["lab"] == (5.0, 0.0) and places["kitchen"] == (20.0, 3.5)
    svg = network_svg(world, net, {"careful": [[5.0, 0.0], [10.0, 0.0]]})
    root = ET.fromstring(svg)
    texts = {t.text for t in root.iter("{http://www.w3.org/2000/svg}text")}
    assert texts == set(net.places)
    titles = {t.text for t in root.iter("{http://www.w3.org/2000/svg}title")}
    assert {r.name for r in net.routes} <= titles


def test_the_report_has_a_row_per_condition_and_route():
    cond = {
        "errands": {"success": 19, "total": 20},
        "legs": {
            "success": 60, "total": 61,
            "by_route": {"lab_to_library": {"success": 9, "total": 10}},
            "alone": {"lab_to_library": {"success": 3, "total": 3}},
        },
        "handovers_without_stop": {"count": 40, "total": 41},
        "replans": 2,
        "patrol": {"loops_completed": 10, "drift_m": 0.01, "loop_errors_m": [0.1],
                   "ending": "finished"},
        "final_error_m": 0.2,
    }  # fmt: skip
    text = report({"conditions": {"careful": cond}})
    assert "| careful | 19/20 | 60/61 | 40/41 | 2 | 10 | 0.01 m | 0.2 m |" in text
    assert "| careful | lab_to_library | 9/10 | 3/3 |" in text
