"""What a model was learned on, written beside its FSM as ``learned_on.yaml``.

A model folder says which robot recorded its trials (the description's name, a SHA-256 of its
content, and the description itself as ``robot.yaml``), the topics each stream came from, the
clock the stamps were read on, the world and route if the trials name them, and the places the
route goes ``from`` and ``to`` if it was taught between named places (``ima teach --from --to``).
A world given as a file is copied into the folder as ``world.yaml``, so the model finds it again
from anywhere and evaluates in the world it was taught in, not in a built-in of the same name.
``ima run`` and ``ima evaluate`` default to these, and refuse another robot, naming both.
"""

from __future__ import annotations

import hashlib
import json
import shutil
import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from ima.config import read_yaml, to_plain, validate
from ima.errors import ImaError, ImaWarning
from ima.robot import Robot, load_robot
from sequencer.learn.trial import Trial

LEARNED_ON_FILE = "learned_on.yaml"
ROBOT_FILE = "robot.yaml"
WORLD_FILE = "world.yaml"


def robot_digest(robot: Robot) -> str:
    """SHA-256 of a description's content (its values, not its file's spelling or place)."""
    plain = {k: v for k, v in to_plain(robot).items() if k != "file"}
    text = json.dumps(plain, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()


@dataclass(frozen=True)
class LearnedOn:
    """The robot, topics, clock, world and route of a model's trials."""

    robot: str
    robot_sha256: str
    topics: dict[str, str] = field(default_factory=dict)
    clock: str = ""
    world: str = ""  # a built-in world's name or the model folder's world.yaml
    world_source: str = ""  # where the world file was when the model was learned
    route: str = ""
    origin: str = ""  # the place the route was taught from ("from" in the file)
    destination: str = ""  # the place it was taught to ("to")
    folder: Path | None = None

    @property
    def robot_file(self) -> Path | None:
        return None if self.folder is None else self.folder / ROBOT_FILE

    def check_robot(self, given: str | Path | Robot) -> Robot:
        """The robot ``given`` if it is the one learned on; an error naming both if not."""
        robot = given if isinstance(given, Robot) else load_robot(given)
        digest = robot_digest(robot)
        if robot.name != self.robot or digest != self.robot_sha256:
            raise ImaError(
                f"the model was learned on robot '{self.robot}' (description sha256 "
                f"{self.robot_sha256[:12]}), and the robot given is '{robot.name}' (sha256 "
                f"{digest[:12]})",
                file=self.folder / LEARNED_ON_FILE if self.folder else None,
                key="--robot",
                hint=f"leave --robot out to use the model's own ({self.robot_file}), or learn "
                "the route again with this robot's trials",
            )
        return robot


def _given_robot(trial: Trial) -> Robot | None:
    """The description a trial was recorded or imported with."""
    meta = trial.metadata
    for key in ("robot_given", "robot_description"):
        described = meta.get(key)
        if isinstance(described, dict):
            return validate(Robot, described, file=meta.get("path"))
    name = meta.get("robot")
    return load_robot(name) if isinstance(name, str) and name else None


def learned_on(trials: Sequence[Trial]) -> tuple[LearnedOn, Robot | None]:
    """What ``trials`` were learned on, and the robot's description."""
    first = trials[0]
    robot = _given_robot(first)
    meta = first.metadata
    topics = dict(robot.topics) if robot is not None else {}
    clocks = sorted({str(t.metadata.get("clock", "simulator" if "seed" in t.metadata else ""))
                     for t in trials})  # fmt: skip
    return (
        LearnedOn(
            robot=robot.name if robot is not None else str(meta.get("robot", "")),
            robot_sha256=robot_digest(robot) if robot is not None else "",
            topics=topics,
            clock=", ".join(c for c in clocks if c),
            world=str(meta.get("world", "") or ""),
            route=str(meta.get("route", "") or ""),
            origin=str(meta.get("from", "") or ""),
            destination=str(meta.get("to", "") or ""),
        ),
        robot,
    )


def write_learned_on(folder: str | Path, trials: Sequence[Trial]) -> Path:
    """``learned_on.yaml``, ``robot.yaml`` and (a world file's copy) ``world.yaml``."""
    folder = Path(folder)
    info, robot = learned_on(trials)
    doc: dict[str, Any] = {
        "robot": {"name": info.robot, "sha256": info.robot_sha256, "file": ROBOT_FILE},
        "topics": info.topics,
        "clock": info.clock,
        "route": info.route or None,
        "world": None,
    }
    if info.origin or info.destination:
        doc["from"], doc["to"] = info.origin or None, info.destination or None
    if robot is not None:
        (folder / ROBOT_FILE).write_text(yaml.safe_dump(to_plain(robot), sort_keys=False))
    world = info.world
    if world:
        path = Path(world)
        if path.suffix in (".yaml", ".yml"):
            if not path.is_file():
                warnings.warn(
                    f"the trials' world file '{world}' is not there to keep with the model: "
                    "give --world FILE to `ima run` and `ima evaluate`",
                    ImaWarning,
                    stacklevel=2,
                )
                doc["world"] = {"source": world}
            else:
                shutil.copyfile(path, folder / WORLD_FILE)
                doc["world"] = {
                    "file": WORLD_FILE,
                    "source": str(path.resolve()),
                    "sha256": hashlib.sha256(path.read_bytes()).hexdigest(),
                }
        else:
            doc["world"] = {"name": world}
    out = folder / LEARNED_ON_FILE
    head = "# what this model was learned on; `ima run` and `ima evaluate` default to it\n"
    out.write_text(head + yaml.safe_dump(doc, sort_keys=False))
    return out


def read_learned_on(folder: str | Path) -> LearnedOn | None:
    """A model folder's ``learned_on.yaml``; None for a model learned before it was written."""
    folder = Path(folder)
    path = folder / LEARNED_ON_FILE
    if not path.is_file():
        return None
    doc = read_yaml(path, what="model provenance").value
    if not isinstance(doc, dict):
        raise ImaError("not a mapping", file=path)
    robot = doc.get("robot") or {}
    world = doc.get("world") or {}
    world_ref = ""
    if isinstance(world, dict):
        if world.get("file"):
            world_ref = str(folder / str(world["file"]))
        elif world.get("name"):
            world_ref = str(world["name"])
    return LearnedOn(
        robot=str(robot.get("name", "")),
        robot_sha256=str(robot.get("sha256", "")),
        topics={str(k): str(v) for k, v in (doc.get("topics") or {}).items()},
        clock=str(doc.get("clock") or ""),
        world=world_ref,
        world_source=str(world.get("source", "")) if isinstance(world, dict) else "",
        route=str(doc.get("route") or ""),
        origin=str(doc.get("from") or ""),
        destination=str(doc.get("to") or ""),
        folder=folder,
    )


def model_defaults(
    folder: str | Path,
    robot: str | None,
    world: str | None,
    route: str | None,
    fallback: tuple[str, str, str] = ("scooter", "", ""),
) -> tuple[str, str, str]:
    """(robot, world, route) for a command on the model in ``folder``: each as given, else what
    the model was learned on, else ``fallback`` (world ``""`` for a model learned without one);
    a robot other than the model's is an error."""
    info = read_learned_on(folder)
    if info is None:
        return robot or fallback[0], world or fallback[1], route or fallback[2]
    if robot is not None:
        info.check_robot(robot)
        chosen_robot = robot
    else:
        chosen_robot = (
            str(info.robot_file)
            if info.robot_file and info.robot_file.is_file()
            else (info.robot or fallback[0])
        )
    if world is None and not info.world:  # learned on a real robot's recordings: no world
        return chosen_robot, "", route or info.route
    return chosen_robot, world or info.world, route or info.route or fallback[2]
