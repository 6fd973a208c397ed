"""A launcher's run folder: its ipc endpoints and graph spec, private to the user, and owned.

The folder is made 0700, so no other user can reach its ipc sockets. It records the launcher's
PID and that process's start time; a launcher removes, at start, the run folders of launchers
that are gone (killed before they could clean up), and only those.
"""

from __future__ import annotations

import os
import shutil
import tempfile
from pathlib import Path

PREFIX = "ima-run-"
OWNER = "owner"


def _started(pid: int) -> str | None:
    """The start time of process ``pid`` (clock ticks since boot), None if there is none."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return None
    return stat.rsplit(")", 1)[1].split()[19]


def _alive(pid: int, started: str) -> bool:
    now = _started(pid)
    if now is not None:
        return now == started or started == ""
    try:
        os.kill(pid, 0)  # not Linux: no start time to compare, the PID alone
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def make(base: Path | None = None) -> Path:
    """A new run folder (mode 0700) owned by this process."""
    folder = Path(tempfile.mkdtemp(prefix=PREFIX, dir=base))
    folder.chmod(0o700)
    pid = os.getpid()
    (folder / OWNER).write_text(f"{pid} {_started(pid) or ''}\n")
    return folder


def _owned(base: Path | None) -> list[tuple[Path, bool]]:
    """This user's run folders with whether their launcher still runs."""
    root = Path(base if base is not None else tempfile.gettempdir())
    out = []
    for folder in root.glob(f"{PREFIX}*"):
        try:
            if folder.is_symlink() or folder.stat().st_uid != os.getuid():
                continue
            pid_text, _, started = (folder / OWNER).read_text().strip().partition(" ")
            pid = int(pid_text)
        except (OSError, ValueError):
            continue  # not a launcher's folder, or one still being made
        out.append((folder, _alive(pid, started)))
    return out


def remove_stale(base: Path | None = None) -> list[Path]:
    """Remove the run folders whose owning launcher is gone; the folders removed."""
    removed = []
    for folder, alive in _owned(base):
        if not alive:
            shutil.rmtree(folder, ignore_errors=True)
            removed.append(folder)
    return removed


def live(base: Path | None = None) -> list[Path]:
    """This user's run folders whose launcher is still running, newest first."""
    folders = [folder for folder, alive in _owned(base) if alive]
    return sorted(folders, key=lambda f: f.stat().st_mtime, reverse=True)
