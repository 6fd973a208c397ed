"""Every loader of a person-written file refuses hostile or broken input with one ImaError.

Graph, world and FSM files go through one YAML reader and one validation; whatever the bytes,
the answer is a loaded value or an error naming the file (and the line where there is one),
never a traceback, never a hang, never memory eaten by an alias bomb.
"""

from __future__ import annotations

from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from ima.config import read_yaml
from ima.config.yaml import MAX_BYTES, MAX_VALUES, _Reader
from ima.errors import ImaError
from ima.graph import load_graph
from sequencer.fsm.spec import read_fsm
from sims.world_file import load_world

LOADERS = {"graph": load_graph, "world": load_world, "fsm": read_fsm}

BOMB = "a: &a [x, x, x, x, x, x, x, x, x, x]\n" + "".join(
    f"{n}: &{n} [{', '.join([f'*{p}'] * 10)}]\n"
    for p, n in zip("abcdefgh", "bcdefghi", strict=True)
)

HOSTILE = {
    "alias bomb": BOMB.encode(),
    "recursive alias": b"agents: &a\n  x: *a\n",
    "binary": bytes(range(256)) * 4,
    "latin-1": "name: caf\xe9\n".encode("latin-1"),
    "python tag": b"agents: !!python/object/apply:os.system ['true']\n",
    "duplicate key": b"name: a\nname: b\n",
    "empty": b"",
    "a list": b"- 1\n- 2\n",
    "unclosed": b"agents: {a: [1, 2\n",
    "deep nesting": b"a: " + b"[" * 5000 + b"]" * 5000 + b"\n",
}


@pytest.mark.parametrize("loader", LOADERS)
@pytest.mark.parametrize("case", HOSTILE)
def test_hostile_files_give_one_error_naming_the_file(tmp_path: Path, loader: str, case: str):
    path = tmp_path / "bad.yaml"
    path.write_bytes(HOSTILE[case])
    with pytest.raises(ImaError) as err:
        LOADERS[loader](path)
    assert err.value.file == str(path)


def test_an_alias_bomb_is_refused_after_a_bounded_amount_of_work(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """Counted in values made, not seconds: the bomb's 10**9 values stop at the budget."""
    made: list[int] = []
    convert = _Reader.convert

    def counting(self: _Reader, *args: object) -> object:
        made.append(1)
        return convert(self, *args)  # type: ignore[arg-type]

    monkeypatch.setattr(_Reader, "convert", counting)
    with pytest.raises(ImaError, match=f"expands to more than {MAX_VALUES} values") as err:
        read_yaml(BOMB, "bomb.yaml")
    assert err.value.line is not None
    assert MAX_VALUES <= len(made) <= MAX_VALUES + 1


def test_a_file_too_big_is_refused_before_it_is_read(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    path = tmp_path / "big.yaml"
    path.write_bytes(b"# padding\n" * (MAX_BYTES // 10 + 1))

    def no_reading(*args: object, **kwargs: object) -> bytes:
        raise AssertionError("the file was read")

    monkeypatch.setattr(Path, "read_bytes", no_reading)
    monkeypatch.setattr(Path, "read_text", no_reading)
    monkeypatch.setattr(Path, "open", no_reading)
    with pytest.raises(ImaError, match="MB a graph file may have"):
        load_graph(path)


def test_non_utf8_names_the_line(tmp_path: Path) -> None:
    path = tmp_path / "w.yaml"
    path.write_bytes(b"name: a\n\ndescription: caf\xe9\n")
    with pytest.raises(ImaError, match="not UTF-8") as err:
        load_world(path)
    assert err.value.line == 3


@pytest.mark.parametrize(
    ("value", "words"),
    [
        (".nan", "finite number"),
        (".inf", "finite number"),
        ("1.0e+12", "less than or equal to 10000"),
        ("-3", "greater than 0"),
        ("'20'", "valid number"),
        ("true", "valid number"),
    ],
)
def test_a_rate_must_be_a_finite_number_in_range(tmp_path: Path, value: str, words: str):
    path = tmp_path / "g.yaml"
    path.write_text(f"agents:\n  t:\n    kind: talker\n    rate: {value}\n")
    with pytest.raises(ImaError, match=words) as err:
        load_graph(path)
    assert err.value.line == 4 and err.value.key == "agents.t.rate"


def test_a_negative_count_is_refused(tmp_path: Path) -> None:
    path = tmp_path / "g.yaml"
    path.write_text("agents:\n  t:\n    kind: talker\n    params: {count: -5}\n")
    with pytest.raises(ImaError, match="greater than or equal to 0") as err:
        load_graph(path)
    assert err.value.key == "agents.t.params.count" and err.value.line == 4


yaml_ish = st.text(
    alphabet=st.sampled_from(list("ab:-[]{}&*!,'\"#|>.0123456789 \n\t")), max_size=200
)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(text=yaml_ish, loader=st.sampled_from(sorted(LOADERS)))
def test_any_text_loads_or_fails_with_an_ima_error(tmp_path_factory, text: str, loader: str):
    path = tmp_path_factory.mktemp("fuzz") / "f.yaml"
    path.write_text(text)
    try:
        LOADERS[loader](path)
    except ImaError as err:
        assert err.file == str(path)
