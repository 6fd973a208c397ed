"""Values that parse but are nonsense are refused, and inputs that are not files (devices,
pipes, bad command lines) end in an error message: no traceback, no hang."""

from __future__ import annotations

from pathlib import Path

import fuzz_corpus
import pytest
from fuzz_corpus import Outcome


@pytest.mark.parametrize("case", fuzz_corpus.nonsense_cases(), ids=lambda c: c.how)
def test_a_nonsense_value_is_refused_naming_where(case: fuzz_corpus.Case, tmp_path: Path) -> None:
    path = tmp_path / f"{case.loader}.yaml"
    path.write_bytes(case.data)
    load = (
        fuzz_corpus.security_check if case.loader == "graph" else fuzz_corpus.LOADERS[case.loader]
    )
    a = fuzz_corpus.attempt(lambda: load(path))
    assert a.outcome is Outcome.REFUSED, a.text
    assert a.error is not None and (a.error.file is not None or a.error.key is not None)


def test_devices_pipes_and_bad_command_lines_end_in_a_message(tmp_path: Path) -> None:
    outcomes = {
        what: fuzz_corpus.attempt(call, bound=60.0).outcome
        for what, call in fuzz_corpus.input_cases(tmp_path)
    }
    bad = {w: o for w, o in outcomes.items() if o is not Outcome.REFUSED}
    assert bad == {}
