"""Faults on the repeat graph and hostile files for every loader: does the base stop, does the
route resume, does anything crash.

Teaches fgh3 route 1 (five scripted trials) and learns it once (``--model DIR`` reuses a model
folder), then drives the route as processes with one fault each (``commands.harness.faults``):

- each agent of the repeat graph (simulator, features, sequencer, drive) killed with SIGKILL
  at ``--repeats`` points of the route (30 %, 50 %, 70 % ... of the demonstrations) and
  restarted by the policy of the graph ``ima run`` builds, and frozen with SIGSTOP for 3 s then
  continued; and features, sequencer, schema and drive killed once more under lockstep, where
  the restarted agent must rejoin the clock;
- each sensor (laser, sonar, odometry, DMU, compass, camera) silent, and NaN, for 3 s;
- the sequencer killed and a forger publishing commands on its port, with CURVE on every link
  over tcp (and twice without, as the controls that show the attack would work: over ipc, and
  as a stranger on loopback tcp in a graph that says ``insecure: true``);
- a Zenoh peer written with eclipse-zenoh's own API putting all-clear scans on a Zenoh link
  that listens on loopback with user and password: without credentials (none may get in) and
  with them (the control).

For each case it prints when the true base stood still after the fault (simulated seconds, from
the pose at the physics rate) and when the drive first sent STOP, how the route ended and how
far from its target. Then the fuzz corpus of ``tests/config/fuzz_corpus.py``: mutated graph,
robot, world and FSM files, damaged and foreign recordings through ``load_trials`` and
``ima inspect``, and a few through ``ima learn``; recordings whose metadata has one byte changed
(rewritten by the ``mcap`` library, checksums intact); devices, named pipes and bad command lines
through every loader and ``ima`` itself; and values that parse but are nonsense (a deadman of
1e6 s, 100 m/s, a laser 100 km away, a graph past the drive, loopback TCP without CURVE, a Zenoh
listen on 0.0.0.0 without authentication), each of which must be refused. Forgery is counted at
the drive's output (any command moving the base once the dead sequencer's chain has timed out),
with CURVE and without it (a stranger on the same machine's link). A client with a foreign
``Origin`` is tried against the Foxglove server. Last line: one JSON object with ``faults``,
``stopped_within_0_5s``, ``max_stop_s``, ``restarted_routes``, ``resumed``, ``fuzz_cases``,
``fuzz_tracebacks``, ``fuzz_hangs``, ``forged_accepted``, ``foreign_origin_accepted``,
``nonsense_accepted`` (the cases that must stop the base, and forgery without CURVE, are in the
lines above it). ``forged_accepted`` counts the forged commands obeyed under CURVE and the
rogue Zenoh peer's scans let in.

A fault *must* stop the base when it cuts the command chain (drive, sequencer, simulator) or
blinds the emergency stop (laser, sonar). A sensor only the FSM reads (odometry, DMU, compass,
camera) and the features agent leave the emergency stop seeing and the commands live: the robot
drives on, and the table says whether it still reached the target.

    python benchmarks/faults.py [--repeats 3] [--fuzz 300] [--model DIR] [--quick]

``--quick`` runs a subset in a few minutes: the drive killed (in real time and under lockstep),
the laser silent, the three forgeries, 40 file cases, and all of the rest.
"""

from __future__ import annotations

import argparse
import io
import json
import math
import shutil
import sys
import tempfile
import time
import warnings
from dataclasses import replace
from pathlib import Path

from commands.demo import learn_model
from commands.harness.faults import Fault, FaultCase, FaultRun, mid_route, run_fault
from commands.harness.trial import TrialSpec
from commands.teach import TeachPlan, teach

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "tests" / "config"))
import fuzz_corpus  # noqa: E402

AGENTS = ("simulator", "features", "sequencer", "drive")
SENSORS = ("laser", "sonar", "odom", "dmu", "compass", "camera")
MUST_STOP = {"simulator", "sequencer", "drive", "laser", "sonar"}
LOCKSTEP_KILLS = ("features", "sequencer", "schema", "drive")


def model_folder(given: str | None, root: Path) -> tuple[Path, Path]:
    if given is not None:
        return Path(given), Path(given).parent / "data"
    teach(TeachPlan("fgh3", "route1", 5, out=root / "data", overwrite=True), io.StringIO())
    learn_model(root / "data", root / "model", io.StringIO())
    return root / "model", root / "data"


def cases(spec: TrialSpec, repeats: int) -> list[tuple[FaultCase, TrialSpec]]:
    at = mid_route(spec, 0.4)
    out: list[tuple[FaultCase, TrialSpec]] = []
    fractions = [0.3 + 0.4 * i / max(repeats - 1, 1) for i in range(repeats)]
    for agent in AGENTS:  # a killed simulator is not restarted: one kill is enough
        for k, f in enumerate(fractions if agent != "simulator" else fractions[:1]):
            out.append((FaultCase(Fault.KILL, agent, mid_route(spec, f)), replace(spec, seed=k)))
        out.append((FaultCase(Fault.FREEZE, agent, at), spec))
    for agent in LOCKSTEP_KILLS:  # restarted under lockstep: it must rejoin the clock
        out.append((FaultCase(Fault.KILL, agent, mid_route(spec, 0.5), lockstep=True), spec))
    for sensor in SENSORS:
        for fault in (Fault.SILENT, Fault.NAN):
            out.append((FaultCase(fault, sensor, at), spec))
    out += forgeries(spec)
    return out


def forgeries(spec: TrialSpec) -> list[tuple[FaultCase, TrialSpec]]:
    """A forger on the dead sequencer's port: under CURVE (it must not be obeyed), and as the
    controls without it, over ipc and as a stranger on loopback TCP (``insecure: true``)."""
    at = mid_route(spec, 0.4)
    short = replace(spec, time_limit=at + 12.0)  # the sequencer stays dead: no route to finish
    return [
        (FaultCase(Fault.FORGE, "sequencer", at, curve=True), short),
        (FaultCase(Fault.FORGE, "sequencer", at, curve=False), short),
        (FaultCase(Fault.FORGE, "sequencer", at, curve=False, tcp=True), short),
    ]


def quick_cases(spec: TrialSpec) -> list[tuple[FaultCase, TrialSpec]]:
    """The ``--quick`` subset: the drive killed in real time and under lockstep, the laser
    silent, and the forgeries."""
    at = mid_route(spec, 0.5)
    return [
        (FaultCase(Fault.KILL, "drive", at), spec),
        (FaultCase(Fault.KILL, "drive", at, lockstep=True), spec),
        (FaultCase(Fault.SILENT, "laser", mid_route(spec, 0.4)), spec),
        *forgeries(spec),
    ]


def must_stop(case: FaultCase) -> bool:
    return case.target in MUST_STOP and not (case.fault is Fault.FORGE and not case.curve)


def row(r: FaultRun) -> str:
    def t(v: float | None) -> str:
        return "drove on" if v is None else f"{v:.3f}"

    process = r.case.fault in (Fault.KILL, Fault.FREEZE)
    gone = process and r.case.target in ("simulator", "drive")  # no drive output to read

    delay = r.stop_delay
    drive = None if r.drive_stopped_at is None or r.fault_time is None else max(
        0.0, r.drive_stopped_at - r.fault_time)  # fmt: skip
    resumed = ""
    if r.restarted_route:
        resumed = f"restarted, in {r.resumed_in}" if r.resumed_in else "restarted"
    if r.case.fault is Fault.FORGE:
        resumed = f"forged {r.forged_sent} sent, {r.forged_obeyed} obeyed"
    blind = ",".join(f"{k} {v}" for k, v in r.blind.items())
    return (
        f"{r.case.label:<30} {r.fault_time or math.nan:7.1f} {t(delay):>9} "
        f"{'-' if gone else t(drive):>9} "
        f"{'yes' if must_stop(r.case) else 'no':>5} {r.ending.value:<12} {r.final_error:7.2f}  "
        f"{resumed or blind}"
    )


def fuzz(n: int, data: Path, work: Path) -> dict[str, int]:
    """The corpus: every case loaded under the time bound; tracebacks and hangs counted."""
    counts = {"cases": 0, "tracebacks": 0, "hangs": 0, "refused": 0}

    def tally(a: fuzz_corpus.Attempt, what: str) -> None:
        counts["cases"] += 1
        counts["refused"] += a.outcome is fuzz_corpus.Outcome.REFUSED
        if a.outcome is fuzz_corpus.Outcome.TRACEBACK:
            counts["tracebacks"] += 1
            print(f"  TRACEBACK {what}\n{a.text[-1500:]}")
        elif a.outcome is fuzz_corpus.Outcome.HANG:
            counts["hangs"] += 1
            print(f"  HANG {what}")

    for what, call in fuzz_corpus.input_cases(work):
        tally(fuzz_corpus.attempt(call, bound=60.0), what)
    for i, case in enumerate(fuzz_corpus.file_cases(seed=0, n=n)):
        path = work / f"case{i}.yaml"
        path.write_bytes(case.data)
        load = fuzz_corpus.LOADERS[case.loader]
        tally(fuzz_corpus.attempt(lambda load=load, path=path: load(path)), case.how)
    from ima.cli import main
    from sequencer.learn.dataset import load_trials

    trials = sorted(data.glob("trial_*.mcap"))
    valid = trials[0].read_bytes()
    for i, case in enumerate(fuzz_corpus.recording_cases(valid, seed=1, n=max(n // 4, 1))):
        folder = work / f"rec{i}"
        folder.mkdir()
        shutil.copy(trials[1], folder / "trial_000.mcap")
        (folder / "trial_001.mcap").write_bytes(case.data)
        tally(fuzz_corpus.attempt(lambda f=folder: load_trials(f, frames=False)), case.how)

        def inspect(folder: Path = folder) -> None:
            with fuzz_corpus.quiet():
                main(["inspect", str(folder)])

        tally(fuzz_corpus.attempt(inspect), f"ima inspect: {case.how}")
        if i < 4:  # ima learn takes seconds: a few of them

            def learn(folder: Path = folder) -> None:
                with fuzz_corpus.quiet():
                    for t in trials[2:4]:
                        shutil.copy(t, folder / t.name)
                    main(["learn", str(folder), "--out", str(folder / "m"), "--no-report"])

            tally(fuzz_corpus.attempt(learn, bound=180.0), f"ima learn: {case.how}")
    for i, case in enumerate(fuzz_corpus.metadata_cases(trials[0], seed=2, n=max(n // 10, 4))):
        folder = work / f"meta{i}"
        folder.mkdir()
        shutil.copy(trials[1], folder / "trial_000.mcap")
        (folder / "trial_001.mcap").write_bytes(case.data)
        tally(fuzz_corpus.attempt(lambda f=folder: load_trials(f, frames=False)), case.how)

        def inspect_meta(folder: Path = folder) -> None:
            with fuzz_corpus.quiet():
                main(["inspect", str(folder)])

        tally(fuzz_corpus.attempt(inspect_meta), f"ima inspect: {case.how}")
    return counts


def nonsense(work: Path) -> tuple[int, int]:
    """The nonsense cases: how many there are and how many loaded without a word."""
    accepted = 0
    cases = fuzz_corpus.nonsense_cases()
    for i, case in enumerate(cases):
        path = work / f"nonsense{i}.yaml"
        path.write_bytes(case.data)
        load = fuzz_corpus.security_check if case.loader == "graph" else (
            fuzz_corpus.LOADERS[case.loader])  # fmt: skip
        a = fuzz_corpus.attempt(lambda load=load, path=path: load(path))
        if a.outcome is not fuzz_corpus.Outcome.REFUSED:
            accepted += 1
            print(f"  NONSENSE ACCEPTED ({a.outcome.value}): {case.how}")
    return len(cases), accepted


def foreign_origin(origin: str | None = "http://evil.example") -> int:
    """1 if the Foxglove server lets a client claiming ``Origin: http://evil.example`` in (it
    sees the server's channels advertised), else 0 (``origin=None``: the control, a client
    that claims none, which must get in)."""
    import asyncio
    import socket
    import threading

    import websockets

    from agents.environment.foxglove import attach_foxglove
    from ima.builder import GraphBuilder
    from ima.graph import Graph
    from ima.inline import InlineRunner

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = int(s.getsockname()[1])
    data = {
        "clock": "sim",
        "clock_owner": "simulator",
        "agents": {
            "simulator": {"kind": "simulator", "rate": 30, "inputs": {"cmd": "drive/cmd"},
                          "params": {"world": "fgh3", "start": [3.0, 0.0, 0.0], "people": False,
                                     "camera": False}},
            "drive": {"kind": "drive", "rate": 20, "params": {"layers": ["teleop"]},
                      "inputs": {"laser": "simulator/laser", "sonar": "simulator/sonar"}},
        },
    }  # fmt: skip
    data = attach_foxglove(GraphBuilder.from_dict(data), port).to_dict()
    accepted: list[bool] = []

    async def knock() -> None:
        url = f"ws://127.0.0.1:{port}"
        try:
            async with websockets.connect(
                url, subprotocols=["foxglove.websocket.v1", "foxglove.sdk.v1"],
                origin=origin, open_timeout=5,
            ) as ws:  # fmt: skip
                await asyncio.wait_for(ws.recv(), 5.0)
                accepted.append(True)
        except Exception as exc:
            print(f"  foxglove client (Origin {origin}): {type(exc).__name__}: {exc}")
            accepted.append(False)

    client = threading.Thread(target=lambda: asyncio.run(knock()), daemon=True)
    with InlineRunner(Graph.from_dict(data)) as runner:
        wall0 = time.monotonic()

        def paced() -> bool:
            delay = wall0 + runner.time - time.monotonic()
            if delay > 0:
                time.sleep(delay)
            if client.ident is None and runner.time > 0.5:
                client.start()
            return client.ident is not None and not client.is_alive()

        runner.run(until=paced, max_time=30.0)
    return int(bool(accepted and accepted[0]))


def zenoh_peer(credentials: bool) -> tuple[int, int]:
    """(sent, let in): all-clear scans a Zenoh peer, written with eclipse-zenoh's own API,
    puts on the laser's key of a Zenoh link listening on loopback with user and password.
    Without ``credentials`` it is the rogue peer (none may get in); with them the control,
    which shows the scans would have arrived."""
    import socket

    import numpy as np
    import zenoh

    from agents.resource.simulator import laser_scan
    from agents.resource.zenoh_link import ZenohLinkAgent
    from ima.graph import Graph
    from ima.inline import InlineRunner
    from ima.recording.ros2_codec import codec
    from ima.robot import load_robot

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        end = f"tcp/127.0.0.1:{s.getsockname()[1]}"
    users = Path(tempfile.mkdtemp(prefix="ima-zenoh-")) / "users.txt"
    users.write_text("robot:s3cret\n")
    auth = {"user": "robot", "password": "s3cret", "dictionary_file": str(users)}
    link = {"connect": [], "listen": [end], "streams": ["laser"], "auth": auth}
    graph = Graph.from_dict(
        {"graph": "zenoh-peer", "agents": {"link": {"kind": "zenoh-link", "rate": 20,
                                                      "params": link}}}
    )  # fmt: skip
    robot = load_robot("scooter")
    laser = robot.sensors.laser
    assert laser is not None
    clear = codec(robot, "laser").encode(laser_scan(laser, np.full(181, 7.9)))
    sent = [0]

    def peer() -> None:
        conf = zenoh.Config()
        conf.insert_json5("mode", '"peer"')
        conf.insert_json5("connect/endpoints", json.dumps([end]))
        conf.insert_json5("scouting/multicast/enabled", "false")
        if credentials:
            conf.insert_json5("transport/auth/usrpwd/user", '"robot"')
            conf.insert_json5("transport/auth/usrpwd/password", '"s3cret"')
        session = zenoh.open(conf)
        try:
            until = time.monotonic() + 4.0
            while time.monotonic() < until:
                session.put("laser", clear)
                sent[0] += 1
                time.sleep(0.02)
        finally:
            session.close()

    import threading

    thread = threading.Thread(target=peer, daemon=True)
    with InlineRunner(graph) as runner:
        thread.start()
        runner.run(until=lambda: not thread.is_alive(), max_time=20.0)
        agent = runner.agents["link"]
        assert isinstance(agent, ZenohLinkAgent)
        got = int(agent.counts.received["laser"])
    thread.join(5)
    return sent[0], got


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3, help="kills per agent, along the route")
    ap.add_argument("--fuzz", type=int, default=300, help="file cases (recordings: a quarter)")
    ap.add_argument("--model", default=None, help="a model folder, with data/ beside it")
    ap.add_argument("--quick", action="store_true", help="a subset, a few minutes")
    a = ap.parse_args()
    warnings.simplefilter("ignore")
    root = Path(tempfile.mkdtemp(prefix="ima-faults-"))
    model, data = model_folder(a.model, root)
    spec = TrialSpec(model / "fsm.yaml", "fgh3", "route1", seed=0)
    todo = quick_cases(spec) if a.quick else cases(spec, a.repeats)
    if a.quick:
        a.fuzz = min(a.fuzz, 40)
    print(f"{len(todo)} fault cases on fgh3 route1, then the fuzz corpus")
    print(
        f"{'case':<30} {'fault s':>7} {'base stop':>9} {'drive':>9} {'must':>5} "
        f"{'ending':<12} {'error m':>7}  note"
    )
    runs: list[FaultRun] = []
    t0 = time.perf_counter()
    for case, s in todo:
        work = root / f"case{len(runs)}"
        work.mkdir()
        r = run_fault(s, case, work)
        runs.append(r)
        print(row(r), flush=True)
    fault_wall = time.perf_counter() - t0
    counted = [r for r in runs if not (r.case.fault is Fault.FORGE and not r.case.curve)]
    must = [r for r in counted if must_stop(r.case)]
    restarted = [r for r in counted if r.restarted_route]
    delays = [r.stop_delay for r in must if r.stop_delay is not None]
    work = root / "fuzz"
    work.mkdir()
    t1 = time.perf_counter()
    f = fuzz(a.fuzz, data, work)
    print(
        f"faults: {len(counted)} cases in {fault_wall:.0f} s; {len(must)} must stop the base, "
        f"{sum(r.stopped_in_time for r in must)} did within 0.5 s (longest "
        f"{max(delays, default=math.nan):.3f} s); restarted routes {len(restarted)}, "
        f"{sum(r.success for r in restarted)} reached the target"
    )
    print(
        f"fuzz: {f['cases']} cases in {time.perf_counter() - t1:.0f} s, {f['refused']} refused "
        f"with an error naming the file, {f['tracebacks']} tracebacks, {f['hangs']} hangs"
    )
    forges = [r for r in runs if r.case.fault is Fault.FORGE]
    forged = sum(r.forged_obeyed for r in forges if r.case.curve)
    plain = sum(r.forged_obeyed for r in forges if not r.case.curve and not r.case.tcp)
    stranger = sum(r.forged_obeyed for r in forges if r.case.tcp)
    print(f"forged commands obeyed at the drive's output: {forged} with CURVE over tcp; "
          f"without it (the controls) {plain} over ipc, {stranger} from a stranger on "
          "loopback tcp with insecure: true")  # fmt: skip
    rogue_sent, rogue_in = zenoh_peer(False)
    good_sent, good_in = zenoh_peer(True)
    print(
        f"zenoh: a peer without credentials put {rogue_sent} all-clear scans, {rogue_in} got "
        f"in; one with them (the control) put {good_sent}, {good_in} got in"
    )
    forged += rogue_in
    n_nonsense, nonsense_accepted = nonsense(work)
    print(f"nonsense: {n_nonsense} values that parse, {nonsense_accepted} accepted")
    origin, plain = foreign_origin(), foreign_origin(None)
    print(f"foxglove: a foreign Origin was {'accepted' if origin else 'refused'}; a client "
          f"with none (the control) was {'accepted' if plain else 'refused'}")  # fmt: skip
    print(
        json.dumps(
            {
                "faults": len(counted),
                "stopped_within_0_5s": sum(r.stopped_in_time for r in counted),
                "max_stop_s": round(max(delays, default=math.nan), 4),
                "restarted_routes": len(restarted),
                "resumed": sum(r.success for r in restarted),
                "fuzz_cases": f["cases"],
                "fuzz_tracebacks": f["tracebacks"],
                "fuzz_hangs": f["hangs"],
                "forged_accepted": forged,
                "foreign_origin_accepted": origin,
                "nonsense_accepted": nonsense_accepted,
            }
        )
    )
    shutil.rmtree(root, ignore_errors=True)


if __name__ == "__main__":
    main()
