"""Where the trials of an evaluation run: one after the other here, or as tasks on Dask.

Every trial is independent and seeded (a :class:`~commands.harness.trial.TrialSpec` holds all
it needs), so an evaluation is a map of :func:`~commands.harness.trial.run_trial` over specs.
:class:`TrialPool` runs that map serially (the default, and what ``ima demo`` uses), on a local
Dask cluster of ``workers`` processes, or on an existing cluster at ``scheduler``
(``tcp://HOST:8786``). Results come back in the specs' order whatever order they finish in, so a
summary is the same to the bit for any number of workers. A worker that dies mid-trial has its
trial run again elsewhere (Dask reschedules the tasks of a lost worker); each result is kept
once, by its index.

A cluster's machines need not share a disk: on a scheduler, the files the trials read (each
model's ``fsm.yaml`` and ``exemplar.npz``, a world or robot file given by path, a stretched
world) go to every worker once, as a :class:`Bundle` of bytes; a task ships only its spec (a few
hundred bytes) and a reference to the bundle, and runs from the worker's own copy.
"""

from __future__ import annotations

import dataclasses
import hashlib
import os
import tempfile
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any, TypeVar

from commands.harness.trial import TrialRun, TrialSpec, run_trial
from ima.errors import ImaError

T = TypeVar("T")
QUIET_WORKERS = {"distributed.worker.profile.enabled": False}
"""Dask settings of the pool's own workers: no statistical profiler competing with the trial."""
Progress = Callable[[int, int], None]  # finished so far, of how many


class TrialPool:
    """Run trials serially (``workers=1`` and no scheduler), on a local Dask cluster, or on
    the cluster at ``scheduler``. Use it as a context manager: the cluster lives inside."""

    def __init__(self, workers: int | None = 1, scheduler: str | None = None) -> None:
        if workers is not None and workers < 1:
            raise ImaError(f"--workers {workers}: give at least one", key="--workers")
        self.workers = workers
        self.scheduler = scheduler
        self._client: Any = None
        self._cluster: Any = None

    @property
    def serial(self) -> bool:
        return self.scheduler is None and self.workers == 1

    def __enter__(self) -> TrialPool:
        if self.serial:
            return self
        try:
            from dask.distributed import Client, LocalCluster
        except ImportError:
            key = "--scheduler" if self.scheduler is not None else "--workers"
            raise ImaError(
                "trials in parallel need Dask, which is not installed",
                key=key,
                hint=f"pip install 'ima-scooter[scale]', or leave {key} out for one worker",
            ) from None
        if self.scheduler is not None:
            try:
                self._client = Client(self.scheduler, timeout="10s")
            except OSError as exc:
                raise ImaError(
                    f"cannot reach the Dask scheduler at {self.scheduler}: {exc}",
                    key="--scheduler",
                    hint="start one with `dask scheduler` and its workers with `dask worker`",
                ) from None
        else:
            import dask

            n = self.workers or os.cpu_count() or 1
            # The workers inherit this config. Dask's profiler samples every worker's stack
            # every 10 ms under the GIL: measured here, a trial runs 13 % slower beside it.
            with dask.config.set(QUIET_WORKERS):
                self._cluster = LocalCluster(
                    n_workers=n,
                    threads_per_worker=1,
                    processes=True,
                    dashboard_address=None,
                    host="127.0.0.1",
                )
            self._client = Client(self._cluster)
        return self

    def __exit__(self, *exc: object) -> None:
        if self._client is not None:
            self._client.close()
        if self._cluster is not None:
            self._cluster.close()
        self._client = self._cluster = None

    def map(
        self,
        specs: Sequence[TrialSpec],
        progress: Progress | None = None,
        task: Callable[[TrialSpec], T] = run_trial,  # type: ignore[assignment]
    ) -> list[T]:
        """``task(spec)`` for every spec, in the specs' order."""
        total = len(specs)
        if self._client is None:
            if not self.serial:
                raise ImaError("a parallel pool is used inside its `with` block")
            out = []
            for i, spec in enumerate(specs):
                out.append(task(spec))
                if progress is not None:
                    progress(i + 1, total)
            return out
        from dask.distributed import as_completed

        name = getattr(task, "__name__", "task")  # a key per task and trial: no mix-ups
        if self.scheduler is not None:  # another machine's disk: ship the files once
            files = self._client.scatter(Bundle.of(specs), broadcast=True, hash=False)
            futures = {
                self._client.submit(
                    _shipped, task, spec, files, key=f"{name}-{i}-{_token(spec)}", retries=2
                ): i
                for i, spec in enumerate(specs)
            }
        else:
            futures = {
                self._client.submit(task, spec, key=f"{name}-{i}-{_token(spec)}", retries=2): i
                for i, spec in enumerate(specs)
            }
        results: dict[int, T] = {}
        for done, future in enumerate(as_completed(futures), start=1):
            results[futures[future]] = future.result()
            if progress is not None:
                progress(done, total)
        return [results[i] for i in range(total)]


@dataclasses.dataclass(frozen=True)
class Bundle:
    """The files a batch of trials reads, by the path their specs name them with."""

    files: dict[str, bytes]

    @classmethod
    def of(cls, specs: Sequence[TrialSpec]) -> Bundle:
        wanted: set[Path] = set()
        for spec in specs:
            wanted |= {Path(spec.fsm), spec.model / "exemplar.npz"}
            wanted |= {Path(p) for p in (spec.world, spec.robot) if Path(p).suffix in _FILES}
        return cls({str(p): p.read_bytes() for p in sorted(wanted) if p.is_file()})

    @property
    def digest(self) -> str:
        h = hashlib.sha1()
        for name, data in sorted(self.files.items()):
            h.update(name.encode() + b"\0" + hashlib.sha1(data).digest())
        return h.hexdigest()[:16]

    def unpack(self, root: Path | None = None) -> dict[str, str]:
        """Write the files under ``root`` (once per bundle: a temporary folder named by its
        digest), each folder of the originals kept together; original path -> local path."""
        base = (root or Path(tempfile.gettempdir()) / "ima-trials") / self.digest
        where = {}
        for name, data in self.files.items():
            p = Path(name)
            local = base / hashlib.sha1(str(p.parent).encode()).hexdigest()[:12] / p.name
            if not local.exists() or local.read_bytes() != data:
                local.parent.mkdir(parents=True, exist_ok=True)
                tmp = local.with_suffix(local.suffix + f".{os.getpid()}")
                tmp.write_bytes(data)
                tmp.replace(local)  # atomic: tasks on one worker may unpack side by side
            where[name] = str(local)
        return where

    def localise(self, spec: TrialSpec, root: Path | None = None) -> TrialSpec:
        """``spec`` reading this bundle's local copies."""
        where = self.unpack(root)
        return dataclasses.replace(
            spec,
            fsm=Path(where.get(str(Path(spec.fsm)), str(spec.fsm))),
            world=where.get(spec.world, spec.world),
            robot=where.get(spec.robot, spec.robot),
        )


_FILES = (".yaml", ".yml")


def _shipped(task: Callable[[TrialSpec], T], spec: TrialSpec, files: Bundle) -> T:
    """A task on a worker of a cluster: run from the bundle's copies, report the spec given."""
    out = task(files.localise(spec))
    if isinstance(out, TrialRun):
        return dataclasses.replace(out, spec=spec)
    return out


def _token(spec: TrialSpec) -> str:
    from dask.base import tokenize

    return str(tokenize(repr(spec)))[:12]


__all__ = ["Bundle", "TrialPool", "TrialRun"]
