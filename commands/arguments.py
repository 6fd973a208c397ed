"""Argument types the commands share: a bad value is refused by argparse, not by a traceback."""

from __future__ import annotations

import argparse

MAX_SEED = 2**63 - 1


def seed(text: str) -> int:
    """A seed: a whole number from 0 (numpy's generators take no negative seed)."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"a seed is a whole number, not {text!r}") from None
    if not 0 <= value <= MAX_SEED:
        raise argparse.ArgumentTypeError(f"a seed is from 0 to {MAX_SEED}, not {value}")
    return value
