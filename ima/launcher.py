"""The launcher and supervisor: every agent its own OS process, restarted per its policy.

Workers are ``python -m ima.worker`` children in their own process groups; their output comes
back line by line prefixed with the agent's name. They start together, after each has seen its
subscribers (no slow joiner loses the first messages), and stop together: on SIGINT/SIGTERM, on
an agent's ``stop_graph``, on a timeout, or when a crashed agent is past its restart limit, in
which case the result names the agent and carries its traceback.
"""

from __future__ import annotations

import contextlib
import json
import os
import shutil
import signal
import subprocess
import sys
import threading
import time
from collections import deque
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TextIO

import zmq

from ima import run_folder
from ima.errors import ImaError
from ima.graph import Graph
from ima.security import check_exposure, load_curve
from ima.stand_in import declarations
from ima.stop import Stop, StopKind
from ima.transport import CONTROL, endpoints

STATUS_FILE = "status.json"  # the run's state, rewritten every STATUS_PERIOD s
STATUS_PERIOD = 1.0
START_TIMEOUT = 30.0  # s for a graph's agents to be ready, plus START_PER_AGENT for each
START_PER_AGENT = 1.0  # (a graph's ``start_timeout`` replaces the sum; each agent's process
# takes about 1.3 s of CPU to be ready: 61 of them start in about 40 s on 2 cores)
EXIT_GRACE = 1.0  # s an agent whose teardown is done gets to leave before it is killed


@dataclass
class AgentExit:
    name: str
    exit_code: int | None = None
    restarts: int = 0
    backoffs: list[float] = field(default_factory=list)  # seconds waited before each restart
    traceback: str | None = None
    gaps: dict[str, int] = field(default_factory=dict)  # messages each input missed


@dataclass
class LaunchResult:
    """How a launched graph ended: 0 for a clean stop, non-zero naming the agent that failed."""

    exit_code: int
    stop: Stop
    agents: dict[str, AgentExit] = field(default_factory=dict)

    @property
    def reason(self) -> str:
        """The launcher's line about the end, as printed by ``ima launch``."""
        return self.stop.sentence


def worker_path() -> list[str]:
    """The agent processes' ``PYTHONPATH``: the folder the framework was imported from first,
    then this process's path and ``PYTHONPATH``, the working directory last. A user's project
    folder holding ``robots/``, ``agents/``, ``commands/`` or ``sims/`` never hides the
    installed packages, and a ``module:Class`` of the user's own is still found."""
    here = str(Path(__file__).resolve().parents[1])
    cwd = os.path.realpath(os.getcwd())
    extra = (os.environ.get("PYTHONPATH") or "").split(os.pathsep)
    out: list[str] = []
    for p in [here, *sys.path, *extra]:
        if p and p not in out and os.path.realpath(p) != cwd:
            out.append(p)
    return [*out, cwd]


class _Worker:
    def __init__(self, name: str) -> None:
        self.name = name
        self.proc: subprocess.Popen[bytes] | None = None
        self.ready = False
        self.finished = False
        self.restart_at: float | None = None
        self.restart_times: deque[float] = deque()
        self.tail: deque[str] = deque(maxlen=200)
        self.crash_text: str | None = None
        self.info = AgentExit(name)
        self.pump: threading.Thread | None = None


class Launcher:
    """Runs the agents of ``graph`` on this machine: all of them, or with ``as_host`` those of
    that host of a multi-host graph (``keys``: the key directory, overriding the graph's)."""

    def __init__(
        self,
        graph: Graph,
        output: TextIO | None = None,
        as_host: str | None = None,
        keys: str | None = None,
        watched: Iterable[str] = (),
    ) -> None:
        """``watched``: outputs (``agent/output``) a :class:`~ima.tap.Tap` will listen to; their
        publishers wait for it as for the graph's own subscribers, so it misses nothing."""
        self.graph = graph
        self.output = output if output is not None else sys.stdout
        self._out_lock = threading.Lock()
        local = _local_agents(graph, as_host)
        check_exposure(graph)
        if graph.unsafe_wiring:
            sys.stderr.write(
                f"WARNING: graph '{graph.name}' says unsafe_wiring: true: a command may reach "
                "the base without passing the drive's deadman, emergency stop and limits\n"
            )
            sys.stderr.flush()
        load_curve(graph, as_host, keys)  # a missing or unreadable key fails here, not in a worker
        run_folder.remove_stale()
        self.run_dir = run_folder.make()
        self.ends = endpoints(graph, self.run_dir)
        self.spec_path = self.run_dir / "graph.json"
        self.watched = sorted(set(watched))
        for address in self.watched:
            if address not in self.ends:
                raise ImaError(f"no output '{address}' to watch in graph '{graph.name}'")
        spec: dict[str, Any] = {
            "graph": graph.to_dict(),
            "endpoints": self.ends,
            # each output's message type, so a listing needs no agent class imported
            "types": {
                f"{a}/{o}": t.type_name
                for a in graph.order
                for o, t in graph.agents[a].cls.outputs.items()
                if f"{a}/{o}" in self.ends
            },
            # what the workers need of each kind to stand in for it (ima.stand_in)
            "kinds": declarations(graph),
            "as_host": as_host,
            "keys": keys,
            "watched": self.watched,
        }
        self.workers = {n: _Worker(n) for n in local}
        self.start_timeout = graph.start_timeout or (START_TIMEOUT + START_PER_AGENT * len(local))
        spec["start_timeout"] = self.start_timeout  # what the workers wait for subscribers
        self.spec_path.write_text(json.dumps(spec, indent=1))
        self._status_due = 0.0
        self.started = False
        self.signalled: str | None = None
        self.ctx = zmq.Context()
        self.control = self.ctx.socket(zmq.ROUTER)
        self.control.setsockopt(zmq.LINGER, 0)
        self.control.bind(self.ends[CONTROL])
        self.env = dict(os.environ, PYTHONPATH=os.pathsep.join(worker_path()))
        self.env["PYTHONUNBUFFERED"] = "1"

    # --- processes --------------------------------------------------------------------------
    def spawn(self, w: _Worker, restarted: bool = False) -> None:
        # -P: the working directory is not put first on the worker's path (see worker_path)
        cmd = [sys.executable, "-P", "-m", "ima.worker", str(self.spec_path), w.name]
        if restarted:
            cmd.append("--restarted")
        w.ready = False
        w.crash_text = None
        w.proc = subprocess.Popen(
            cmd,
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            stdin=subprocess.DEVNULL,
            env=self.env,
            start_new_session=True,
        )
        w.pump = threading.Thread(target=self._pump, args=(w, w.proc), daemon=True)
        w.pump.start()

    def _pump(self, w: _Worker, proc: subprocess.Popen[bytes]) -> None:
        assert proc.stdout is not None
        for raw in proc.stdout:
            line = raw.decode(errors="replace").rstrip("\n")
            w.tail.append(line)
            with self._out_lock:
                try:
                    self.output.write(f"[{w.name}] {line}\n")
                    self.output.flush()
                except ValueError:  # output closed under us
                    pass

    def _kill(self, proc: subprocess.Popen[bytes]) -> None:
        with contextlib.suppress(ProcessLookupError, PermissionError):
            os.killpg(proc.pid, signal.SIGKILL)

    def send(self, name: str, *frames: bytes) -> None:
        with contextlib.suppress(zmq.ZMQError):  # a gone worker is handled by the supervisor
            self.control.send_multipart([name.encode(), *frames], zmq.NOBLOCK)

    # --- supervising ------------------------------------------------------------------------
    def run(self, timeout: float | None = None) -> LaunchResult:
        handlers = self._install_signals()
        try:
            for w in self.workers.values():
                self.spawn(w)
            return self._supervise(timeout)
        finally:
            self._stop_all()
            self._restore_signals(handlers)
            self.ctx.destroy(linger=0)
            shutil.rmtree(self.run_dir, ignore_errors=True)

    def _supervise(self, timeout: float | None) -> LaunchResult:
        t0 = time.monotonic()
        start_timeout = self.start_timeout
        while True:
            if self.signalled is not None:
                return self._result(0, Stop(StopKind.SIGNAL, None, f"stopped by {self.signalled}"))
            now = time.monotonic()
            if timeout is not None and now - t0 > timeout:
                return self._result(0, Stop(StopKind.TIMEOUT, None, f"timeout after {timeout:g} s"))
            if not self.started and now - t0 > start_timeout:
                late = [w.name for w in self.workers.values() if not w.ready]
                what = f"agents not ready after {start_timeout:g} s: {late}"
                return self._result(1, Stop(StopKind.NOT_READY, late[0] if late else None, what))
            if self.control.poll(20):
                result = self._on_control()
                if result is not None:
                    return result
            if now >= self._status_due:
                self._status_due = now + STATUS_PERIOD
                self._write_status()
            for w in self.workers.values():
                if w.restart_at is not None and now >= w.restart_at:
                    w.restart_at = None
                    self.spawn(w, restarted=True)
                elif w.proc is not None and w.proc.poll() is not None:
                    result = self._on_exit(w)
                    if result is not None:
                        return result
            if all(w.finished for w in self.workers.values()):
                return self._result(0, Stop(StopKind.ALL_FINISHED, None, "every agent finished"))

    def _write_status(self) -> None:
        """The run's state for ``ima graph show``: each agent's process, restarts and gaps."""
        agents = {
            name: {
                "pid": w.proc.pid if w.proc is not None else None,
                "running": w.proc is not None and w.proc.poll() is None,
                "ready": w.ready,
                "restarts": w.info.restarts,
                "exit_code": w.info.exit_code,
                "gaps": w.info.gaps,
            }
            for name, w in self.workers.items()
        }
        doc = {"graph": self.graph.name, "started": self.started, "agents": agents}
        tmp = self.run_dir / "status.json.tmp"
        with contextlib.suppress(OSError):
            tmp.write_text(json.dumps(doc))
            tmp.replace(self.run_dir / STATUS_FILE)

    def _on_control(self) -> LaunchResult | None:
        while True:
            try:
                ident, kind, *rest = self.control.recv_multipart(zmq.NOBLOCK)
            except zmq.Again:
                return None
            w = self.workers.get(ident.decode())
            if w is None:
                continue
            if kind == b"ready":
                w.ready = True
                if self.started:
                    self.send(w.name, b"start")
                elif all(x.ready for x in self.workers.values()):
                    self.started = True
                    for x in self.workers.values():
                        self.send(x.name, b"start")
            elif kind == b"stop_graph":
                reason, code, agent = (*(r.decode() for r in rest), "", "", "")[:3]
                stop = Stop(StopKind.REQUESTED, agent or w.name, reason, code or None)
                return self._result(0, stop)
            elif kind == b"crash":
                w.crash_text = rest[0].decode(errors="replace") if rest else None
            elif kind == b"gaps" and rest:
                self._take_gaps(w, rest[0])

    @staticmethod
    def _take_gaps(w: _Worker, frame: bytes) -> None:
        with contextlib.suppress(ValueError, AttributeError):
            w.info.gaps = {str(k): int(v) for k, v in json.loads(frame).items()}

    def _on_exit(self, w: _Worker) -> LaunchResult | None:
        assert w.proc is not None
        code = w.proc.returncode
        w.proc = None
        for other in self.workers.values():  # under lockstep, no one waits for it from now on
            if other is not w and other.proc is not None:
                self.send(other.name, b"down", w.name.encode())
        if w.pump is not None:
            w.pump.join(1.0)  # the last lines carry the traceback
        pending = self._on_control()
        if pending is not None and code == 0:
            return pending
        w.info.exit_code = code
        if code != 0:
            w.info.traceback = w.crash_text or _traceback_from(w.tail)
        policy = self.graph.agents[w.name].restart
        wants = policy.policy == "always" or (policy.policy == "on-failure" and code != 0)
        if not wants:
            if code == 0:
                w.finished = True
                return None
            return self._failed(w, code, "its restart policy is 'never'")
        now = time.monotonic()
        while w.restart_times and now - w.restart_times[0] > policy.window:
            w.restart_times.popleft()
        if len(w.restart_times) >= policy.max_restarts:
            return self._failed(
                w, code, f"restarted {len(w.restart_times)} times within {policy.window:g} s"
            )
        delay = policy.backoff * (2 ** len(w.restart_times))
        w.restart_times.append(now)
        w.info.restarts += 1
        w.info.backoffs.append(min(delay, 30.0))
        w.restart_at = now + min(delay, 30.0)
        self._say(f"agent '{w.name}' exited with code {code}; restarting in {delay:.2f} s")
        return None

    def _failed(self, w: _Worker, code: int, why: str) -> LaunchResult:
        text = w.info.traceback or "(no traceback)"
        what = f"agent '{w.name}' failed with exit code {code} ({why}):\n{text}"
        return self._result(1, Stop(StopKind.AGENT_FAILED, w.name, what))

    def _result(self, code: int, stop: Stop) -> LaunchResult:
        return LaunchResult(code, stop, {n: w.info for n, w in self.workers.items()})

    def _say(self, text: str) -> None:
        with self._out_lock:
            self.output.write(f"[ima] {text}\n")
            self.output.flush()

    def _stop_all(self) -> None:
        """Ask every agent to stop, then give each its own grace (``grace:`` in the graph) to
        finish its teardown before it is killed; all graces run at the same time. An agent
        that said its teardown is done gets :data:`EXIT_GRACE` more to leave, then goes
        quietly (many interpreters exiting at once on few cores take a while)."""
        live = {w.name: w for w in self.workers.values() if w.proc is not None}
        for w in live.values():
            self.send(w.name, b"stop")
        t0 = time.monotonic()
        done: dict[str, float] = {}
        while live:
            now = time.monotonic()
            for name in self._torn_down():
                done.setdefault(name, now)
            for w in list(live.values()):
                assert w.proc is not None
                grace = self.graph.agents[w.name].grace
                if w.proc.poll() is None:
                    if w.name in done:
                        if now < done[w.name] + EXIT_GRACE:
                            continue
                    elif now < t0 + grace:
                        continue
                    else:
                        self._say(f"agent '{w.name}' did not stop within {grace:g} s; killed")
                self._kill(w.proc)  # also whatever the agent started in its process group
                w.proc.wait()
                code = w.proc.returncode if w.name not in done else 0
                if w.info.exit_code is None or code != 0:
                    w.info.exit_code = code
                w.proc = None
                del live[w.name]
            if live:
                self.control.poll(20)

    def _torn_down(self) -> list[str]:
        """The agents whose 'done' (teardown finished) has come in on the control channel; the
        final gap counts they send before it are kept."""
        names: list[str] = []
        while True:
            try:
                ident, kind, *rest = self.control.recv_multipart(zmq.NOBLOCK)
            except zmq.Again:
                return names
            if kind == b"done":
                names.append(ident.decode())
            elif kind == b"gaps" and rest and (w := self.workers.get(ident.decode())):
                self._take_gaps(w, rest[0])

    def _install_signals(self) -> dict[int, Any] | None:
        if threading.current_thread() is not threading.main_thread():
            return None
        previous: dict[int, Any] = {}
        for sig in (signal.SIGINT, signal.SIGTERM):

            def handler(signum: int, frame: object) -> None:
                self.signalled = signal.Signals(signum).name

            previous[sig] = signal.signal(sig, handler)
        return previous

    def _restore_signals(self, previous: dict[int, Any] | None) -> None:
        if previous:
            for sig, handler in previous.items():
                signal.signal(sig, handler)


def _local_agents(graph: Graph, as_host: str | None) -> list[str]:
    """The agents this launcher runs, in graph order."""
    if not graph.hosts:
        if as_host is not None:
            raise ImaError(f"--as {as_host}: graph '{graph.name}' declares no hosts")
        return list(graph.order)
    if as_host is None:
        raise ImaError(
            f"graph '{graph.name}' spans hosts {', '.join(graph.hosts)}",
            hint="say which one this machine is: ima launch GRAPH --as HOST",
        )
    if as_host not in graph.hosts:
        raise ImaError(f"--as {as_host}: no such host", hint=f"hosts: {', '.join(graph.hosts)}")
    local = [n for n in graph.order if graph.agents[n].host == as_host]
    if not local:
        raise ImaError(f"no agent of graph '{graph.name}' runs on host '{as_host}'")
    return local


def _traceback_from(lines: deque[str]) -> str | None:
    text = list(lines)
    for i in range(len(text) - 1, -1, -1):
        if text[i].startswith("Traceback"):
            return "\n".join(text[i:])
    return "\n".join(text[-20:]) if text else None


def run_graph(
    graph: Graph,
    timeout: float | None = None,
    output: TextIO | None = None,
    as_host: str | None = None,
    keys: str | None = None,
) -> LaunchResult:
    """Run ``graph`` as one process per agent until it stops; never raises for agent failures
    (``as_host``, ``keys``: see :class:`Launcher`)."""
    if not graph.agents:
        raise ImaError("the graph has no agents")
    return Launcher(graph, output, as_host, keys).run(timeout)
