"""The network file: the built-in office reads, and every mistake is an error naming the file,
the line and the key, with what to do; random damage never gives anything else."""

from __future__ import annotations

from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.sparse import csr_array
from scipy.sparse.csgraph import connected_components

from commands.go import NETWORKS_DIR, resolve_network
from ima.errors import ImaError
from sequencer.network.network_file import read_network

MODELS = NETWORKS_DIR / "office" / "careful"


def _file(tmp_path: Path, text: str) -> Path:
    p = tmp_path / "net.yaml"
    p.write_text(text)
    return p


GOOD = f"""\
ima_network: 1
name: two
places:
  lab: outside the lab
  library:
  kitchen: by the kitchen
routes:
  - {{from: lab, to: library, model: {MODELS / "lab_to_library"}}}
  - {{from: library, to: kitchen, model: {MODELS / "library_to_kitchen"}}}
"""


def test_the_built_in_office_has_places_routes_and_loops():
    net = read_network(resolve_network("office"))
    assert len(net.places) >= 5 and len(net.routes) >= 7
    names = list(net.places)
    index = {p: i for i, p in enumerate(names)}
    rows = [index[r.origin] for r in net.routes]
    cols = [index[r.destination] for r in net.routes]
    graph = csr_array(([1] * len(rows), (rows, cols)), shape=(len(names),) * 2)
    n, _ = connected_components(graph, directed=True, connection="strong")
    assert n == 1  # every place reachable from every other: the routes make loops
    for r in net.routes:
        assert r.spec.route == r.name and r.length > 5.0


def test_a_good_file_reads(tmp_path: Path):
    net = read_network(_file(tmp_path, GOOD))
    assert [r.name for r in net.routes] == ["lab_to_library", "library_to_kitchen"]
    assert net.places["library"] == ""
    assert net.leaving("library")[0].destination == "kitchen"


BAD = {
    "unknown place": ("to: kitchen", "to: attic", "routes[1].to", "unknown place 'attic'"),
    "no model": (
        "library_to_kitchen}",
        "nowhere}",
        "routes[1].model",
        "ima teach --from library --to kitchen",
    ),
    "unknown key": ("{from: lab,", "{form: lab, from: lab,", "routes[0].form", "unknown key"),
    "version": ("ima_network: 1", "ima_network: 7", "ima_network", "version 7"),
    "to itself": ("to: library, model", "to: lab, model", "routes[0].to", "to itself"),
    "no places": (
        "  lab: outside the lab\n  library:\n  kitchen: by the kitchen\n",
        "  {}\n",
        "",
        "",
    ),
}


@pytest.mark.parametrize("case", list(BAD))
def test_each_mistake_names_where_and_what(tmp_path: Path, case: str):
    old, new, key, words = BAD[case]
    assert old in GOOD
    path = _file(tmp_path, GOOD.replace(old, new, 1))
    with pytest.raises(ImaError) as err:
        read_network(path)
    e = err.value
    assert e.file == str(path.resolve())
    if key:
        assert e.key == key and e.line is not None
    assert words in str(e)


def test_a_missing_file_and_an_unknown_built_in_are_named(tmp_path: Path):
    with pytest.raises(ImaError, match="no network file"):
        read_network(tmp_path / "none.yaml")
    with pytest.raises(ImaError, match="built-in network: office"):
        resolve_network("warehouse")


@settings(
    max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(st.integers(0, len(GOOD) - 1), st.text(min_size=0, max_size=4))
def test_damage_gives_a_clear_error_or_a_network(tmp_path: Path, at: int, junk: str):
    path = _file(tmp_path, GOOD[:at] + junk + GOOD[at + 1 :])
    try:
        read_network(path)
    except ImaError as err:
        assert str(err)
