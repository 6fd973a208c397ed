"""``report.md`` and ``summary.json`` from the experiments' result dicts.

A result dict holds ``title``, ``rows`` (``[what, thesis, ours]``), ``figures`` (paths relative
to the out folder), ``notes`` and ``summary`` (JSON-ready numbers), and optionally ``top``
(figures every reader looks for, put at the top level of ``summary.json``: the comparison's
``policies`` and ``salient_per_boundary``). The report puts one table per experiment, the
thesis's figure beside ours, then its figures and notes; the summary keeps every experiment's
``summary`` under its name, with the wall time it took.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from ima.errors import ImaError

REQUIRED = ("title", "rows")


def _cell(value: object) -> str:
    return str(value).replace("|", "\\|").replace("\n", " ")


def _check(name: str, result: Mapping[str, Any]) -> None:
    missing = [k for k in REQUIRED if k not in result]
    if missing:
        raise ImaError(f"experiment '{name}' result lacks {', '.join(missing)}", key=name)
    for row in result["rows"]:
        if len(row) != 3:
            raise ImaError(
                f"experiment '{name}': a row needs [what, thesis, ours], got {row!r}", key=name
            )


def markdown(results: Mapping[str, Mapping[str, Any]], header: str = "") -> str:
    """The report text: a section per experiment, in the order given."""
    out = ["# The thesis's experiments, reproduced", ""]
    if header:
        out += [header, ""]
    for name, r in results.items():
        _check(name, r)
        seconds = r.get("seconds")
        took = f" ({seconds:.0f} s)" if isinstance(seconds, int | float) else ""
        out += [f"## {r['title']}", "", f"`{name}`{took}", ""]
        out += ["| what | thesis | ours |", "| --- | --- | --- |"]
        out += [f"| {' | '.join(_cell(c) for c in row)} |" for row in r["rows"]]
        out.append("")
        for fig in r.get("figures", []):
            out += [f"![{Path(fig).stem}]({fig})", ""]
        notes = r.get("notes", [])
        if notes:
            out += [f"- {_cell(n)}" for n in notes]
            out.append("")
    return "\n".join(out)


def write(out: str | Path, results: Mapping[str, Mapping[str, Any]], header: str = "") -> Path:
    """Write ``report.md`` and ``summary.json`` into ``out``; returns the report's path."""
    folder = Path(out)
    folder.mkdir(parents=True, exist_ok=True)
    report = folder / "report.md"
    report.write_text(markdown(results, header))
    doc: dict[str, Any] = {
        name: {
            "title": r["title"],
            "seconds": r.get("seconds"),
            "summary": r.get("summary", {}),
            "figures": list(r.get("figures", [])),
        }
        for name, r in results.items()
    }
    for name, r in results.items():
        for key, value in (r.get("top") or {}).items():
            if key in results:
                raise ImaError(f"experiment '{name}' puts '{key}' on top of an experiment")
            doc[key] = value
    (folder / "summary.json").write_text(json.dumps(doc, indent=1, sort_keys=True, default=str))
    return report
