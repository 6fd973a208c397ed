"""How long a person waits for the command line: ``ima --help``, ``ima topic list`` on a running
graph, an agent process ready, ``ima learn`` of 5 trials with its report.

Each is a fresh ``ima`` process (or, for the agent, ``ima.worker`` as the launcher starts one,
timed from its start to its ``ready``), run ``--repeat`` times; the median wall time is given,
and the median CPU time (user + system) beside it, which a loaded machine inflates less. The
5 trials are taught once into ``--data`` (default ``results/startup_data``) if missing.
Goals, on an idle 2-core machine: help < 0.5 s, topic list < 1 s, agent < 1 s, learn < 5 s.

    python benchmarks/startup.py [--repeat 5] [--data DIR]

The last line is JSON with ``help_s``, ``topic_list_s``, ``agent_start_s``,
``learn_5_trials_s`` (and ``*_cpu_s``).
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
IMA = [sys.executable, "-m", "ima.cli"]
TEACH = ["teach", "--world", "fgh3", "--route", "route1", "--trials", "5"]


def timed(cmd: list[str], **kwargs: object) -> tuple[float, float]:
    """(wall s, CPU s of the child) of one command that must succeed."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                   cwd=ROOT, **kwargs)  # type: ignore[call-overload]  # fmt: skip
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu


def median(runs: list[tuple[float, float]]) -> tuple[float, float]:
    return (
        round(statistics.median(r[0] for r in runs), 3),
        round(statistics.median(r[1] for r in runs), 3),
    )


def with_graph(repeat: int) -> tuple[tuple[float, float], tuple[float, float]]:
    """``ima topic list`` against a running talker/listener graph, and how long each of its
    agent processes took from start to ready (the launcher's own record)."""
    proc = subprocess.Popen(
        [*IMA, "launch", "talker_listener", "--set", "talker.count=0", "--timeout", "120"],
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    try:
        deadline = time.monotonic() + 60.0
        while time.monotonic() < deadline:
            listed = subprocess.run([*IMA, "topic", "list"], capture_output=True, cwd=ROOT)
            if listed.returncode == 0:
                break
            time.sleep(0.5)
        listing = median([timed([*IMA, "topic", "list"]) for _ in range(repeat)])
    finally:
        proc.terminate()
        proc.wait(30)
    return listing, median([agent_start() for _ in range(repeat)])


def agent_start() -> tuple[float, float]:
    """What an agent process of the repeat graph pays before its first tick, in a fresh
    interpreter: the worker's imports, the graph read as the worker reads it (every kind of it
    resolved) and the drive agent's setup."""
    code = (
        "import ima.worker; from ima.graph import load_graph;"
        "g = load_graph('sim-repeat'); a = g.agents['drive'];"
        "agent = a.cls('drive', a.params, None); agent.setup()"
    )
    return timed([sys.executable, "-c", code])


def learn(data: Path, repeat: int) -> tuple[float, float]:
    if not list(data.glob("trial_*.mcap")):
        data.mkdir(parents=True, exist_ok=True)
        print(f"teaching 5 trials into {data} (once)", file=sys.stderr, flush=True)
        subprocess.run(
            [*IMA, *TEACH, "--out", str(data), "--overwrite"],
            check=True,
            cwd=ROOT,
        )
    runs = []
    for _ in range(repeat):
        out = Path(tempfile.mkdtemp(prefix="ima-startup-model-"))
        try:
            runs.append(timed([*IMA, "learn", str(data), "--out", str(out)]))
        finally:
            shutil.rmtree(out, ignore_errors=True)
    return median(runs)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--data", type=Path, default=ROOT / "results" / "startup_data")
    args = ap.parse_args()
    env_note = f"{os.cpu_count()} cores, load {os.getloadavg()[0]:.1f}"
    help_s = median([timed([*IMA, "--help"]) for _ in range(args.repeat)])
    print(f"ima --help: {help_s[0]:.3f} s ({help_s[1]:.3f} s CPU)", flush=True)
    listing, agent = with_graph(args.repeat)
    print(f"ima topic list: {listing[0]:.3f} s ({listing[1]:.3f} s CPU)", flush=True)
    print(f"agent process ready: {agent[0]:.3f} s ({agent[1]:.3f} s CPU)", flush=True)
    learned = learn(args.data, max(1, min(args.repeat, 3)))
    print(f"ima learn, 5 trials, report: {learned[0]:.3f} s ({learned[1]:.3f} s CPU)", flush=True)
    print(
        json.dumps(
            {
                "machine": env_note,
                "help_s": help_s[0],
                "help_cpu_s": help_s[1],
                "topic_list_s": listing[0],
                "topic_list_cpu_s": listing[1],
                "agent_start_s": agent[0],
                "agent_start_cpu_s": agent[1],
                "learn_5_trials_s": learned[0],
                "learn_5_trials_cpu_s": learned[1],
            }
        )
    )


if __name__ == "__main__":
    main()
