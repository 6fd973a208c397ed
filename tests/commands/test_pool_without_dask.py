"""Dask is the ``scale`` extra: asking for workers without it is a clear error, one is not."""

from __future__ import annotations

import sys

import pytest

from commands.harness.pool import TrialPool
from ima.errors import ImaError


@pytest.fixture
def no_dask(monkeypatch: pytest.MonkeyPatch) -> None:
    """Dask as a machine without the extra has it: every import of it fails."""
    for name in [n for n in sys.modules if n == "dask" or n.startswith("dask.")]:
        monkeypatch.delitem(sys.modules, name)
    monkeypatch.setitem(sys.modules, "dask", None)
    monkeypatch.setitem(sys.modules, "dask.distributed", None)


@pytest.mark.parametrize(
    ("kwargs", "option"),
    [({"workers": 2}, "--workers"), ({"workers": None}, "--workers"),
     ({"scheduler": "tcp://127.0.0.1:8786"}, "--scheduler")],
)  # fmt: skip
def test_parallel_trials_without_dask_name_the_option_and_the_extra(
    no_dask: None, kwargs: dict[str, object], option: str
) -> None:
    with pytest.raises(ImaError, match="not installed") as err, TrialPool(**kwargs):  # type: ignore[arg-type]
        pass
    assert err.value.key == option and f"key '{option}'" in str(err.value)
    assert "ima-scooter[scale]" in (err.value.hint or "")


def test_one_worker_needs_no_dask(no_dask: None) -> None:
    with TrialPool(workers=1) as pool:
        assert pool.map([1, 2, 3], task=lambda n: n * n) == [1, 4, 9]  # type: ignore[list-item, arg-type, operator]
