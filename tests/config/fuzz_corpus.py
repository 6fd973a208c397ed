"""Hostile inputs for every file loader, and the one way to judge an attempt at loading one.

A case is bytes for one loader: a valid file of its format (the built-in graph, robot and
world, a small FSM) with one value swapped for a hostile one, a key dropped or added, or its
bytes cut, flipped or spliced; or a recording (a synthetic trial) cut, flipped, overwritten or
replaced by a foreign file. :func:`attempt` runs a loader under a time bound and says what
happened: loaded, refused with an :class:`~ima.errors.ImaError` (and whether it named the file,
line and key), a traceback, or a hang. Shared by ``test_loaders_fuzz.py`` and
``benchmarks/faults.py``.
"""

from __future__ import annotations

import contextlib
import enum
import math
import random
import signal
import sys
import traceback
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

import robots
from commands import graphs
from ima.config import read_yaml
from ima.errors import ImaError
from ima.graph import load_graph
from ima.robot import load_robot
from sequencer.fsm.spec import read_fsm
from sims import world_file
from sims.world_file import load_world

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "recording"))
from recording_streams import record  # noqa: E402

BOUND = 5.0  # s any one load may take

FSM = """\
ima_fsm: 1
world: fgh3
route: route1
tau: 0.333333
initial: e1
accepting: [e2]
states:
- name: e1
  behavior: {name: move_forward, params: {v: 0.25}}
  duration: {mean: 9.0, max: 10.0}
  distance: {mean: 2.0, max: 2.5}
  signature: {laser.front: 7.9, compass: 90.0}
- name: e2
  behavior: {name: turn, params: {v: 0.1, omega: 0.4}}
  duration: {mean: 3.0, max: 4.0}
  distance: {mean: 0.5, max: 0.6}
  signature: {laser.front: 2.0, compass: 0.0}
transitions:
- source: e1
  dest: e2
  boundary: 1
  vote: 0.5
  guards:
  - {feature: laser.front, form: level, level: 4.0, direction: falling, before: 8.0, after: 2.0,
     tolerance: 0.2, smoothing: 3, confirm: 2, weight: 1.0}
end: {state: e2, guards: [], distance: {mean: 0.5, tolerance: 0.1}}
"""


def _package_file(package: Any, name: str) -> str:
    return (Path(package.__file__).parent / name).read_text()


def valid_files() -> dict[str, str]:
    """A valid file of each format, as text."""
    return {
        "graph": _package_file(graphs, "sim-repeat.yaml"),
        "robot": _package_file(robots, "scooter.yaml"),
        "world": (Path(world_file.__file__).parent / "worlds" / "fgh3.yaml").read_text(),
        "fsm": FSM,
    }


LOADERS: dict[str, Callable[[Path], Any]] = {
    "graph": load_graph,
    "robot": load_robot,
    "world": load_world,
    "fsm": read_fsm,
}

HOSTILE_VALUES: list[Any] = [
    math.nan,
    math.inf,
    -math.inf,
    -1,
    0,
    1e300,
    -1e300,
    2**70,
    "",
    "x" * 5000,
    "../../../../etc/passwd",
    "${HOME}",
    None,
    True,
    [],
    {},
    [[[[[[[[1]]]]]]]],
    {"a": {"b": {"c": None}}},
    [math.nan] * 50,
    "\x00\x01",
]


class Outcome(enum.StrEnum):
    LOADED = "loaded"
    REFUSED = "refused"  # an ImaError
    TRACEBACK = "traceback"  # any other exception
    HANG = "hang"


@dataclass(frozen=True)
class Attempt:
    outcome: Outcome
    error: ImaError | None = None
    text: str = ""

    def names(self, path: Path) -> bool:
        """Whether a refusal named ``path``."""
        return self.error is not None and self.error.file == str(path)


class _Hang(BaseException):
    pass


def _alarm(signum: int, frame: Any) -> None:
    raise _Hang()


def attempt(fn: Callable[[], Any], bound: float = BOUND) -> Attempt:
    """Run ``fn`` for at most ``bound`` s (main thread only) and say how it went."""
    previous = signal.signal(signal.SIGALRM, _alarm)
    signal.setitimer(signal.ITIMER_REAL, bound)
    try:
        fn()
        return Attempt(Outcome.LOADED)
    except _Hang:
        return Attempt(Outcome.HANG, text=traceback.format_exc())
    except ImaError as err:
        return Attempt(Outcome.REFUSED, err, str(err))
    except Exception:  # what the loaders must never let out
        return Attempt(Outcome.TRACEBACK, text=traceback.format_exc())
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)


# --- the cases ---------------------------------------------------------------------------------


@dataclass(frozen=True)
class Case:
    loader: str
    how: str  # what was done to the valid file
    data: bytes
    key: str | None = None  # the dotted key whose value was swapped, if one was


def _paths(value: Any, prefix: str = "") -> Iterator[tuple[str, list[Any]]]:
    """Every (dotted key, path of keys/indices) in a parsed document."""
    if isinstance(value, dict):
        for k, v in value.items():
            here = f"{prefix}.{k}" if prefix else str(k)
            yield here, [k]
            for sub, path in _paths(v, here):
                yield sub, [k, *path]
    elif isinstance(value, list):
        for i, v in enumerate(value):
            here = f"{prefix}[{i}]"
            yield here, [i]
            for sub, path in _paths(v, here):
                yield sub, [i, *path]


def _plain(text: str, name: str) -> Any:
    def strip(v: Any) -> Any:
        if isinstance(v, dict):
            return {str(k): strip(x) for k, x in v.items()}
        if isinstance(v, list):
            return [strip(x) for x in v]
        return v

    return strip(read_yaml(text, name).value)


def _set(doc: Any, path: list[Any], value: Any, delete: bool = False) -> None:
    node = doc
    for k in path[:-1]:
        node = node[k]
    if delete:
        del node[path[-1]]
    else:
        node[path[-1]] = value


def structured(loader: str, text: str, rng: random.Random) -> Case:
    """The valid file with one value swapped, one key dropped, or a stranger key added."""
    doc = _plain(text, loader)
    keys = list(_paths(doc))
    dotted, path = rng.choice(keys)
    roll = rng.random()
    if roll < 0.7:
        value = rng.choice(HOSTILE_VALUES)
        _set(doc, path, value)
        how = f"{dotted} = {str(value)[:30]!s}"
    elif roll < 0.85:
        _set(doc, path, None, delete=True)
        how, dotted = f"{dotted} dropped", ""
    else:
        target = doc
        for k in path[:-1]:
            target = target[k]
        if isinstance(target, dict):
            target["zz_unknown"] = 1
        how, dotted = f"a stranger key beside {dotted}", ""
    data = yaml.safe_dump(doc, sort_keys=False, allow_unicode=True).encode()
    return Case(loader, how, data, dotted or None)


def damaged(data: bytes, rng: random.Random) -> tuple[str, bytes]:
    """Bytes cut, flipped, spliced with garbage or with a line repeated."""
    roll = rng.random()
    n = len(data)
    if roll < 0.3:
        cut = rng.randrange(0, max(n, 1))
        return f"cut at {cut}", data[:cut]
    if roll < 0.55:
        out = bytearray(data)
        for _ in range(rng.randint(1, 8)):
            i = rng.randrange(n)
            out[i] = rng.randrange(256)
        return "bytes flipped", bytes(out)
    if roll < 0.8:
        i = rng.randrange(n)
        junk = bytes(rng.randrange(256) for _ in range(rng.randint(1, 64)))
        return f"garbage spliced at {i}", data[:i] + junk + data[i:]
    lines = data.splitlines(keepends=True)
    i = rng.randrange(len(lines))
    return f"line {i + 1} repeated", b"".join(lines[: i + 1] + lines[i:])


def file_cases(seed: int, n: int) -> list[Case]:
    """``n`` seeded cases over the four YAML formats."""
    rng = random.Random(seed)
    files = valid_files()
    out = []
    for _ in range(n):
        loader = rng.choice(sorted(files))
        if rng.random() < 0.6:
            out.append(structured(loader, files[loader], rng))
        else:
            how, data = damaged(files[loader].encode(), rng)
            out.append(Case(loader, how, data))
    return out


FOREIGN = {
    "png": b"\x89PNG\r\n\x1a\n" + bytes(200),
    "zip": b"PK\x03\x04" + bytes(100),
    "yaml": b"agents: {}\n",
    "empty": b"",
    "mcap magic only": b"\x89MCAP0\r\n",
    "text": b"hello\n" * 100,
}


def recording_cases(valid: bytes, seed: int, n: int) -> list[Case]:
    """``n`` seeded damaged or foreign recordings made from ``valid`` (an MCAP file's bytes)."""
    rng = random.Random(seed)
    out = []
    for _ in range(n):
        roll = rng.random()
        if roll < 0.2:
            name = rng.choice(sorted(FOREIGN))
            out.append(Case("recording", f"foreign: {name}", FOREIGN[name]))
        elif roll < 0.35:
            i = rng.randrange(len(valid))
            size = rng.randint(1, 4096)
            zeros = valid[:i] + bytes(size) + valid[i + size :]
            out.append(Case("recording", f"{size} bytes zeroed at {i}", zeros))
        else:
            how, data = damaged(valid, rng)
            out.append(Case("recording", how, data))
    return out


def metadata_cases(valid: Path, seed: int, n: int) -> list[Case]:
    """``n`` seeded copies of the recording ``valid`` rewritten by the ``mcap`` library's own
    writer (checksums intact) with one byte of one metadata value changed: JSON that no longer
    parses, or parses to something else."""
    import io

    from mcap.reader import make_reader
    from mcap.writer import Writer

    with valid.open("rb") as f:
        reader = make_reader(f)
        records = [(m.name, dict(m.metadata)) for m in reader.iter_metadata()]
        messages = list(reader.iter_messages())
    rng = random.Random(seed)
    out = []
    for _ in range(n):
        edited = [(name, dict(values)) for name, values in records]
        name, values = rng.choice([r for r in edited if r[1]])
        key = rng.choice(sorted(values))
        text = values[key]
        i = rng.randrange(max(len(text), 1))
        byte = rng.choice('{}[]:,"0 x\x00\xff-e.')
        values[key] = text[:i] + byte + text[i + 1 :]
        buf = io.BytesIO()
        writer = Writer(buf)
        writer.start(profile="", library="fuzz")
        schemas: dict[int, int] = {}
        channels: dict[int, int] = {}
        for schema, channel, message in messages:
            sid = 0
            if schema is not None:
                if schema.id not in schemas:
                    schemas[schema.id] = writer.register_schema(
                        schema.name, schema.encoding, schema.data
                    )
                sid = schemas[schema.id]
            if channel.id not in channels:
                channels[channel.id] = writer.register_channel(
                    channel.topic, channel.message_encoding, sid, dict(channel.metadata)
                )
            writer.add_message(
                channels[channel.id], message.log_time, message.data, message.publish_time,
                message.sequence,
            )  # fmt: skip
        for record_name, record_values in edited:
            writer.add_metadata(record_name, record_values)
        writer.finish()
        how = f"metadata {name}.{key}: byte {i} set to {byte!r}"
        out.append(Case("recording", how, buf.getvalue()))
    return out


def synthetic_recording(path: Path, seconds: float = 3.0) -> bytes:
    """A small valid trial recording (synthetic Scooter streams) at ``path``; its bytes."""
    record(path, seconds=seconds)
    return path.read_bytes()


@contextlib.contextmanager
def quiet() -> Iterator[None]:
    """Standard output and error swallowed (the CLI prints its errors there)."""
    import io

    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
        yield


# --- values that parse but are nonsense, and inputs that are not files ------------------------


@dataclass(frozen=True)
class Nonsense:
    """A valid file with one value that parses but no robot can mean: it must be refused."""

    loader: str
    how: str
    old: str
    new: str

    def data(self) -> bytes:
        text = valid_files()[self.loader]
        if self.old not in text:
            raise AssertionError(f"{self.how}: '{self.old}' is not in the valid {self.loader}")
        return text.replace(self.old, self.new, 1).encode()


def _drive_graph(params: str) -> str:
    return f"agents:\n  drive:\n    kind: drive\n    params:\n      {params}\n"


NONSENSE: list[Nonsense] = [
    Nonsense("robot", "cmd_timeout of 1e6 s", "cmd_timeout: 0.5", "cmd_timeout: 1000000"),
    Nonsense("robot", "max_v of 100 m/s for a 45 kg base", "max_v: 0.5 ", "max_v: 100 "),
    Nonsense("robot", "max_omega of 60 rad/s", "max_omega: 1.0", "max_omega: 60"),
    Nonsense("robot", "sonar range_min equal to its range_max", "range_min: 0.5",
             "range_min: 10.0"),
    Nonsense("robot", "a laser mounted 100 km away", "mount: {x: 0.30, z: 0.45}",
             "mount: {x: 100000, z: 0.45}"),
    Nonsense("robot", "a laser range of 1e30 m", "range_max: 8.0", "range_max: 1e30"),
    Nonsense("robot", "a footprint 1 km long", "length: 1.0", "length: 1000"),
    Nonsense("graph", "the base fed past the drive", "cmd: drive/cmd", "cmd: schema/cmd"),
    Nonsense("graph", "the drive fed its own output", "auto: schema/cmd", "auto: drive/cmd"),
]  # fmt: skip
NONSENSE_GRAPHS: dict[str, str] = {
    "a drive timeout of 1e6 s": _drive_graph("timeout: 1000000"),
    "a drive sensor_timeout of 1e6 s": _drive_graph("sensor_timeout: 1000000"),
    "stop_distance 0": _drive_graph("stop_distance: 0"),
    "a motor schema passing a wish on for 1e6 s": (
        "agents:\n  s:\n    kind: motor-schema\n    params:\n      timeout: 1000000\n"
    ),
    "loopback tcp without CURVE": "transport: tcp\nagents:\n  a:\n    kind: talker\n",
    "a Zenoh link listening on 0.0.0.0 without authentication": (
        "agents:\n  link:\n    kind: zenoh-link\n    params:\n      listen: [tcp/0.0.0.0:7447]\n"
    ),
}


def nonsense_cases() -> list[Case]:
    """Every :data:`NONSENSE` edit and :data:`NONSENSE_GRAPHS` file, as cases to be refused."""
    out = [Case(n.loader, f"nonsense: {n.how}", n.data()) for n in NONSENSE]
    out += [Case("graph", f"nonsense: {how}", text.encode()) for how, text in
            NONSENSE_GRAPHS.items()]  # fmt: skip
    return out


def security_check(path: Path) -> Any:
    """Load a graph and check it as the launcher does before anything starts."""
    from ima.security import check_exposure

    graph = load_graph(path)
    check_exposure(graph, warn=False)
    return graph


#: paths that are not regular files: each loader must refuse them by type, at once
SPECIAL_PATHS = ("/dev/zero", "/dev/urandom", "/dev/null", "/")

#: command lines that must end in an error message, never a traceback or a hang
CLI_CASES: list[list[str]] = [
    ["teach", "--seed", "-5"],
    ["teach", "--seed", "1e3"],
    ["run", "--seed", "-1"],
    ["run", "--fsm", "/dev/zero"],
    ["run", "--fsm", "/dev/urandom"],
    ["keys", "/dev/null"],
    ["launch", "/dev/zero"],
    ["inspect", "/dev/null"],
    ["learn", "/dev/null", "--out", "/dev/null/x"],
]


def input_cases(work: Path) -> list[tuple[str, Callable[[], Any]]]:
    """(what, call) for every special path through every loader, a named pipe as each file,
    and every :data:`CLI_CASES` line through ``ima``'s own entry point."""
    import os

    from ima.cli import main

    out: list[tuple[str, Callable[[], Any]]] = []
    for name, load in LOADERS.items():
        for special in SPECIAL_PATHS:
            out.append((f"{name} from {special}", lambda load=load, p=special: load(Path(p))))
        fifo = work / f"{name}.fifo.yaml"
        if not fifo.exists():
            os.mkfifo(fifo)
        out.append((f"{name} from a named pipe", lambda load=load, p=fifo: load(p)))

    def cli(argv: list[str]) -> None:
        with quiet():
            try:
                code = main(argv)
            except SystemExit as done:  # argparse's exit 2 is its error message, not a crash
                code = done.code if isinstance(done.code, int) else 1
        if code == 2:
            raise ImaError(f"ima {' '.join(argv)}: refused with a message")
        if code:
            raise RuntimeError(f"ima {' '.join(argv)} ended with {code}")

    for argv in CLI_CASES:
        out.append((f"ima {' '.join(argv)}", lambda argv=argv: cli(argv)))
    return out
