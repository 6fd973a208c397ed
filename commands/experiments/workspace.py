"""What the experiments share: taught trials, learned models and evaluations, cached in ``out``.

Several experiments stand on the same data (the campus model serves the outdoor run and the
CI/VI comparison; fgh3 route 1 taught by the careful operator serves the indexes, attention,
operators, trial-count and routes experiments), so teaching, learning and evaluating go
through one :class:`Workspace` that does each once per run. Recordings stay in
``out/data/<world>_<route>_<operator>_<lighting>_s<seed>/`` and evaluations in
``out/cache/`` (keyed by the FSM file's bytes and every evaluation parameter), so a second run
in the same folder only redoes what changed.
"""

from __future__ import annotations

import functools
import hashlib
import io
import json
import pickle
import sys
import time
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TextIO

from commands.harness.evaluation import EvaluationResult, evaluate
from commands.harness.pool import TrialPool
from commands.teach import TeachPlan, teach
from sequencer.learn.demonstration import read_exemplar
from sequencer.learn.model import write_model
from sequencer.learn.pipeline import LearnConfig, LearnResult, learn
from sequencer.learn.trial import Trial

__all__ = ["Model", "Workspace", "read_exemplar", "summary_of"]


@dataclass
class Model:
    """A learned route: the pipeline's result and where its FSM file and mean path were put."""

    name: str
    folder: Path
    result: LearnResult

    @property
    def fsm(self) -> Path:
        return self.folder / "fsm.yaml"


@dataclass
class Workspace:
    """The out folder, the caches, the ``quick`` switch and the progress stream."""

    out: Path
    quick: bool = False
    stream: TextIO = field(default_factory=lambda: sys.stderr)
    _trials: dict[Path, list[Trial]] = field(default_factory=dict)
    _models: dict[str, Model] = field(default_factory=dict)
    _t0: float = field(default_factory=time.monotonic)
    on_line: Callable[[str], None] | None = None  # a progress bar's writer, while one is up
    pool: TrialPool | None = None  # where the evaluation trials run (serially when None)

    def __post_init__(self) -> None:
        self.out = Path(self.out)
        self.out.mkdir(parents=True, exist_ok=True)

    def say(self, text: str) -> None:
        """One progress line on the stream, stamped with the run's elapsed wall time."""
        line = f"[{time.monotonic() - self._t0:6.0f} s] {text}"
        if self.on_line is not None:
            self.on_line(line)
            return
        self.stream.write(line + "\n")
        self.stream.flush()

    def n(self, full: int, quick: int) -> int:
        """A trial count: ``full`` normally, ``quick`` under ``--quick``."""
        return quick if self.quick else full

    # --- teach -----------------------------------------------------------------------------

    def data_folder(
        self,
        world: str,
        route: str,
        operator: str,
        seed: int,
        lighting: str | None,
        robot: str = "scooter",
    ) -> Path:
        tag = f"{world}_{route}_{operator}_{lighting or 'default'}_s{seed}"
        if robot != "scooter":
            tag += f"_{Path(robot).stem}"
        return self.out / "data" / f"{tag}_{world_digest(world)}"

    def trials(
        self,
        world: str,
        route: str,
        n: int,
        operator: str = "careful",
        seed: int = 0,
        lighting: str | None = None,
        robot: str = "scooter",
    ) -> list[Trial]:
        """The first ``n`` scripted teach trials of a recipe (seeds ``seed .. seed + n - 1``),
        taught now with ``robot`` unless the folder already holds them."""
        from sequencer.learn.dataset import load_trials

        folder = self.data_folder(world, route, operator, seed, lighting, robot)
        have = sorted(folder.glob("trial_*.mcap")) if folder.is_dir() else []
        if len(have) < n:
            who = operator if robot == "scooter" else f"{operator}, {robot}"
            self.say(f"teach {world}/{route}: {n} trial(s), {who}, seeds {seed}..")
            log = io.StringIO()
            plan = TeachPlan(
                world=world,
                route=route,
                trials=n,
                operator=operator,
                out=folder,
                seed=seed,
                lighting=lighting,
                overwrite=True,
                robot=robot,
            )
            results = teach(plan, log)
            (folder / "teach.log").write_text(log.getvalue())
            short = [r for r in results if not r.reached]
            if short:
                self.say(f"  {len(short)} trial(s) did not reach the target: see {folder}")
            self._trials.pop(folder, None)
        if folder not in self._trials:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                self._trials[folder] = load_trials(folder)
        return self._trials[folder][:n]

    # --- learn -----------------------------------------------------------------------------

    def learn(self, name: str, trials: list[Trial], config: LearnConfig | None = None) -> Model:
        """``learn`` and its model folder (without the report), under ``out/models/<name>``;
        once per name and run."""
        if name in self._models:
            return self._models[name]
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            result = learn(trials, config)
        folder = self.out / "models" / name
        write_model(result, folder, report=False)
        model = Model(name, folder, result)
        self._models[name] = model
        return model

    def model(self, name: str) -> Model | None:
        return self._models.get(name)

    # --- evaluate --------------------------------------------------------------------------

    def evaluate(
        self,
        fsm: Path,
        world: str,
        route: str,
        trials: int,
        seed: int = 0,
        policy: str = "learned",
        lighting: str | None = None,
        people: bool = True,
        **options: Any,
    ) -> EvaluationResult:
        """:func:`~commands.harness.evaluation.evaluate`, cached on the FSM file's bytes and the
        arguments; ``options`` are its further keywords (``slip``, ``stretch``,
        ``oracle_start``, ``start_noise``, ``sim``)."""
        fsm = Path(fsm)
        key_doc = {
            "fsm": hashlib.sha1(fsm.read_bytes()).hexdigest(),
            "exemplar": hashlib.sha1((fsm.parent / "exemplar.npz").read_bytes()).hexdigest(),
            "args": [world, route, trials, seed, policy, lighting, people],
            "options": {k: _plain(v) for k, v in sorted(options.items())},
            "world": world_digest(world),
            "code": code_digest(),
        }
        key = hashlib.sha1(json.dumps(key_doc, sort_keys=True).encode()).hexdigest()[:16]
        cache = self.out / "cache" / f"eval_{key}.pkl"
        if cache.exists():
            with cache.open("rb") as f:
                cached: EvaluationResult = pickle.load(f)
            return cached
        tag = f"{policy} on {world}/{route}" + (f" ({lighting})" if lighting else "")
        tag += "".join(f" {k}={_plain(v)}" for k, v in sorted(options.items()) if v)
        say: Callable[[str], None] = lambda text: self.say(f"  {tag}: {text}")  # noqa: E731
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            result = evaluate(
                world,
                route,
                fsm,
                trials,
                seed,
                policy,
                lighting=lighting,
                people=people,
                progress=say,
                pool=self.pool,
                **options,
            )
        cache.parent.mkdir(parents=True, exist_ok=True)
        with cache.open("wb") as f:
            pickle.dump(result, f)
        self.say(f"  {tag}: {result.successes}/{len(result.trials)}")
        return result

    def relative(self, path: Path) -> str:
        """``path`` as the report links it: relative to the out folder."""
        try:
            return str(Path(path).resolve().relative_to(self.out.resolve()))
        except ValueError:
            return str(path)


def _plain(value: Any) -> Any:
    """A JSON-ready stand-in for an evaluation option (stretches by their text, dataclasses
    by their fields)."""
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    if hasattr(value, "text") and callable(value.text):
        return value.text()
    if hasattr(value, "__dataclass_fields__"):
        return {k: _plain(getattr(value, k)) for k in value.__dataclass_fields__}
    return value


def world_digest(world: str) -> str:
    """Short hash of a world file: recordings of an edited world are never reused."""
    from sims.world_file import load_world

    return hashlib.sha1(Path(load_world(world).file).read_bytes()).hexdigest()[:8]


@functools.cache
def code_digest() -> str:
    """Hash of the project's sources: a cached evaluation is reused only by the code that ran it."""
    h = hashlib.sha1()
    root = Path(__file__).resolve().parents[2]
    for package in ("agents", "behaviors", "ima", "sequencer", "sims"):
        for path in sorted((root / package).rglob("*.py")):
            h.update(path.read_bytes())
    return h.hexdigest()[:16]


def summary_of(results: list[EvaluationResult]) -> dict[str, Any]:
    """Successes over several evaluation batches, as one figure."""
    n = sum(len(r.trials) for r in results)
    ok = sum(r.successes for r in results)
    return {"successes": ok, "trials": n, "rate": round(ok / n, 3) if n else 0.0}
