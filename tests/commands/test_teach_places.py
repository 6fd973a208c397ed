"""``ima teach --from PLACE --to PLACE``: the world's one route between two places is taught,
and the recordings and the model folder say which places it joins."""

from __future__ import annotations

import io
from pathlib import Path

import pytest

from commands.teach import TeachPlan, teach, trial_graph
from commands.teach_link import link_trial_graph
from ima.cli import main
from ima.errors import ImaError
from ima.recording import read_recording
from sequencer.learn.dataset import load_trials
from sequencer.learn.learned_on import read_learned_on, write_learned_on
from sims.world_file import load_world, parse_world

OFFICE_WAYS = {
    ("lab", "library"): "lab_to_library",
    ("library", "kitchen"): "library_to_kitchen",
    ("kitchen", "printer"): "kitchen_to_printer",
    ("printer", "elevator"): "printer_to_elevator",
    ("elevator", "mailroom"): "elevator_to_mailroom",
    ("mailroom", "lab"): "mailroom_to_lab",
    ("lab", "elevator"): "lab_to_elevator",
    ("printer", "library"): "printer_to_library",
}

TWO_WAYS = """\
name: two_ways
walls:
  - points: [[-2, -2], [12, -2], [12, 8], [-2, 8], [-2, -2]]
  - points: [[1, 1], [9, 1], [9, 5], [1, 5], [1, 1]]
lightings:
  day: {}
places:
  a: [0, 0]
  b: [10, 6.5]
  c: [0, 6.5]
routes:
  south_then_east:
    waypoints: [a, [10, 0], b]
    turns: [left]
  north_then_east:
    waypoints: [a, c, b]
    turns: [right]
"""


@pytest.mark.parametrize(("ends", "name"), OFFICE_WAYS.items())
def test_each_pair_of_places_finds_its_route_of_the_office(ends: tuple[str, str], name: str):
    world = load_world("office")
    route = world.route_between(*ends)
    assert route.name == name
    assert tuple(route.waypoints[0]) == world.places[ends[0]]
    assert tuple(route.waypoints[-1]) == world.places[ends[1]]


def test_a_route_is_not_driven_backwards():
    with pytest.raises(ImaError, match="no route from 'library' to 'lab'") as info:
        load_world("office").route_between("library", "lab")
    assert "lab_to_library (lab -> library)" in str(info.value)  # the routes there are


def test_an_unknown_place_names_the_known_ones():
    with pytest.raises(ImaError, match="no place 'canteen'") as info:
        load_world("office").route_between("lab", "canteen")
    assert "kitchen" in str(info.value) and "--to" in str(info.value)


def test_two_routes_between_the_same_places_ask_for_one_by_name(tmp_path: Path):
    world = parse_world(TWO_WAYS, tmp_path / "two_ways.yaml")
    with pytest.raises(ImaError, match="2 routes from 'a' to 'b'") as info:
        world.route_between("a", "b")
    assert "south_then_east" in str(info.value) and "--route" in str(info.value)


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--from", "lab"], "--from and --to go together"),
        (["--to", "lab"], "--from and --to go together"),
        (["--from", "kitchen", "--to", "lab"], "no route from 'kitchen' to 'lab'"),
    ],
)
def test_bad_places_exit_2_with_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], args: list[str], message: str
) -> None:
    code = main(["teach", "--world", "office", "--out", str(tmp_path / "x"), *args])
    err = capsys.readouterr().err
    assert code == 2 and message in err and "Traceback" not in err
    assert not (tmp_path / "x").exists()


def test_route_and_from_are_exclusive(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as info:
        main(["teach", "--route", "lab_to_library", "--from", "lab", "--to", "library"])
    assert info.value.code == 2
    assert "--from: not allowed with argument --route" in capsys.readouterr().err


def test_the_recording_and_the_model_folder_carry_from_and_to(tmp_path: Path) -> None:
    plan = TeachPlan(
        world="office", origin="library", destination="kitchen", trials=1, out=tmp_path / "d",
        time_limit=4.0, camera=False,
    )  # fmt: skip
    (result,) = teach(plan, io.StringIO())
    meta = read_recording(result.path).metadata
    assert meta["route"] == "library_to_kitchen"
    assert (meta["from"], meta["to"]) == ("library", "kitchen")
    model = tmp_path / "model"
    model.mkdir()
    write_learned_on(model, load_trials(tmp_path / "d", frames=False))
    info = read_learned_on(model)
    assert info is not None
    assert info.route == "library_to_kitchen"
    assert (info.origin, info.destination) == ("library", "kitchen")
    assert info.world == "office"


def test_over_a_link_the_places_are_just_the_names_recorded() -> None:
    plan = TeachPlan(
        out=Path("/tmp/nowhere"), link="zenoh", connect=("tcp/127.0.0.1:7500",),
        origin="front door", destination="lab 3",
    )  # fmt: skip
    world = load_world("fgh3")  # has neither place: a real building's names need not be in it
    g, meta = link_trial_graph(plan, world, world.route("route1"), 0)
    assert (meta["from"], meta["to"]) == ("front door", "lab 3")
    recorded = g.agents["recorder"].params.metadata
    assert (recorded["from"], recorded["to"]) == ("front door", "lab 3")


def test_without_places_nothing_is_recorded_for_them(tmp_path: Path) -> None:
    world = load_world("office")
    plan = TeachPlan(world="office", route="lab_to_library", out=tmp_path)
    graph, meta = trial_graph(plan, world, world.routes["lab_to_library"], 0)
    assert "from" not in meta and "to" not in meta
    assert graph.agents["recorder"].params.route == "lab_to_library"
