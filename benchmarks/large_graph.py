"""How long a large graph of the real agent kinds takes to start: 61 agents (the repeat graph's
chain 14 times over, ``tests/e2e/large_graph.py``) on this machine, from the launch until every
agent is ready, and the CPU its processes used from their start to their stop right after.

``--whole`` makes every agent import every kind of the graph, as before the workers stood
stand-ins in for the kinds they do not run (``ima/stand_in.py``): the comparison.

    python benchmarks/large_graph.py [--model DIR] [--whole]

The last line is JSON with ``agents``, ``ready_s``, ``cpu_s`` (all agents' processes, user +
system), ``cpu_s_per_agent`` and ``start_timeout_s`` (the launcher's default for the graph).
"""

from __future__ import annotations

import argparse
import io
import json
import resource
import shutil
import sys
import tempfile
import threading
import time
import warnings
from pathlib import Path
from typing import Any

import ima.launcher
from commands.demo import learn_model
from commands.teach import TeachPlan, teach
from ima.launcher import Launcher, LaunchResult

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "tests" / "e2e"))
from large_graph import large_graph  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--model", default=None, help="a model folder of fgh3 route1 (else taught)")
    ap.add_argument("--whole", action="store_true", help="every agent imports every kind")
    a = ap.parse_args()
    warnings.simplefilter("ignore")
    root = Path(tempfile.mkdtemp(prefix="ima-large-"))
    if a.model is None:
        teach(TeachPlan("fgh3", "route1", 5, out=root / "data", overwrite=True), io.StringIO())
        learn_model(root / "data", root / "model", io.StringIO())
        model = root / "model"
    else:
        model = Path(a.model)
    if a.whole:

        def nothing(graph: Any) -> dict[str, Any]:
            return {}

        ima.launcher.declarations = nothing  # the workers find no stand-ins: they import all
    graph = large_graph(model / "fsm.yaml")
    launcher = Launcher(graph, io.StringIO())
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    results: list[LaunchResult] = []
    t0 = time.monotonic()
    thread = threading.Thread(target=lambda: results.append(launcher.run(timeout=900)))
    thread.start()
    while thread.is_alive() and not launcher.started:
        time.sleep(0.05)
    ready = time.monotonic() - t0 if launcher.started else None
    launcher.signalled = "SIGTERM"
    thread.join()
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    print(f"{len(graph.agents)} agents {'ready' if ready else 'NOT ready'} after "
          f"{time.monotonic() - t0 if ready is None else ready:.1f} s; "
          f"{results[0].reason if results else 'no result'}")  # fmt: skip
    shutil.rmtree(root, ignore_errors=True)
    print(
        json.dumps(
            {
                "agents": len(graph.agents),
                "ready_s": None if ready is None else round(ready, 2),
                "cpu_s": round(cpu, 1),
                "cpu_s_per_agent": round(cpu / len(graph.agents), 3),
                "start_timeout_s": launcher.start_timeout,
            }
        )
    )


if __name__ == "__main__":
    main()
