"""Faults on the repeat graph and hostile files for every loader: does the base stop, does the
route resume, does anything crash.

Teaches fgh3 route 1 (five scripted trials) and learns it once (``--model DIR`` reuses a model
folder), then drives the route as processes with one fault each (``commands.harness.faults``):

- each agent of the repeat graph (simulator, features, sequencer, drive) killed with SIGKILL
  at ``--repeats`` points of the route (30 %, 50 %, 70 % ... of the demonstrations) and
  restarted by its policy, and frozen with SIGSTOP for 3 s then continued;
- each sensor (laser, sonar, odometry, DMU, compass, camera) silent, and NaN, for 3 s;
- the sequencer killed and a forger publishing commands on its port, with CURVE on every link
  (and once without, as the control that shows the attack would work).

For each case it prints when the true base stood still after the fault (simulated seconds, from
the pose at the physics rate) and when the drive first sent STOP, how the route ended and how
far from its target. Then the fuzz corpus of ``tests/config/fuzz_corpus.py``: mutated graph,
robot, world and FSM files, damaged and foreign recordings through ``load_trials`` and
``ima inspect``, and a few through ``ima learn``. Last line: one JSON object with ``faults``,
``must_stop``, ``stopped_within_0_5s``, ``must_stop_within_0_5s``, ``max_stop_s``,
``restarted_routes``, ``resumed``, ``fuzz_cases``, ``fuzz_tracebacks``, ``fuzz_hangs``,
``forged_accepted``.

A fault *must* stop the base when it cuts the command chain (drive, sequencer, simulator) or
blinds the emergency stop (laser, sonar). A sensor only the FSM reads (odometry, DMU, compass,
camera) and the features agent leave the emergency stop seeing and the commands live: the robot
drives on, and the table says whether it still reached the target.

    python benchmarks/faults.py [--repeats 3] [--fuzz 300] [--model DIR]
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
    for sensor in SENSORS:
        for fault in (Fault.SILENT, Fault.NAN):
            out.append((FaultCase(fault, sensor, at), spec))
    short = replace(spec, time_limit=at + 12.0)  # the sequencer stays dead: no route to finish
    for curve in (True, False):
        out.append((FaultCase(Fault.FORGE, "sequencer", at, curve=curve), short))
    return out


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
        f"{r.case.label:<26} {r.fault_time or math.nan:7.1f} {t(delay):>9} "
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
    return counts


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3, help="kills per agent, along the route")
    ap.add_argument("--fuzz", type=int, default=300, help="file cases (recordings: a quarter)")
    ap.add_argument("--model", default=None, help="a model folder, with data/ beside it")
    a = ap.parse_args()
    warnings.simplefilter("ignore")
    root = Path(tempfile.mkdtemp(prefix="ima-faults-"))
    model, data = model_folder(a.model, root)
    spec = TrialSpec(model / "fsm.yaml", "fgh3", "route1", seed=0)
    todo = cases(spec, a.repeats)
    print(f"{len(todo)} fault cases on fgh3 route1, then the fuzz corpus")
    print(
        f"{'case':<26} {'fault s':>7} {'base stop':>9} {'drive':>9} {'must':>5} "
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
    forged = sum(r.forged_obeyed for r in runs if r.case.fault is Fault.FORGE and r.case.curve)
    control = sum(r.forged_obeyed for r in runs if r.case.fault is Fault.FORGE and not r.case.curve)
    print(f"forged commands obeyed: {forged} with CURVE, {control} without (the control)")
    print(
        json.dumps(
            {
                "faults": len(counted),
                "must_stop": len(must),
                "stopped_within_0_5s": sum(r.stopped_in_time for r in counted),
                "must_stop_within_0_5s": sum(r.stopped_in_time for r in must),
                "max_stop_s": round(max(delays, default=math.nan), 4),
                "restarted_routes": len(restarted),
                "resumed": sum(r.success for r in restarted),
                "fuzz_cases": f["cases"],
                "fuzz_tracebacks": f["tracebacks"],
                "fuzz_hangs": f["hangs"],
                "forged_accepted": forged,
                "forged_accepted_without_curve": control,
            }
        )
    )
    shutil.rmtree(root, ignore_errors=True)


if __name__ == "__main__":
    main()
