"""Field types with their ranges, shared by every schema and every ``Params`` class.

A value read from a file is finite (pydantic refuses NaN and infinities everywhere, see
:mod:`ima.config.validate`) and, with these types, within a range that a robot can mean: a
rate of 10^12 Hz or a count of -5 is a typo, and is refused where it was written.
"""

from __future__ import annotations

from typing import Annotated

from pydantic import Field

MAX_RATE = 10_000.0  # Hz: above every sensor, loop and physics rate a robot here runs
MAX_SECONDS = 1e6  # about 11 days: longer than any run, timeout or window
MAX_METRES = 1e5  # 100 km: any distance on a route or in a world

Hz = Annotated[float, Field(gt=0, le=MAX_RATE)]
RateOrOff = Annotated[float, Field(ge=0, le=MAX_RATE)]  # 0 turns a stream off
Seconds = Annotated[float, Field(ge=0, le=MAX_SECONDS)]
PositiveSeconds = Annotated[float, Field(gt=0, le=MAX_SECONDS)]
Metres = Annotated[float, Field(ge=-MAX_METRES, le=MAX_METRES)]
Distance = Annotated[float, Field(ge=0, le=MAX_METRES)]
PositiveDistance = Annotated[float, Field(gt=0, le=MAX_METRES)]
Speed = Annotated[float, Field(gt=0, le=100.0)]  # m/s
TurnRate = Annotated[float, Field(gt=0, le=100.0)]  # rad/s
Fraction = Annotated[float, Field(ge=0, le=1)]
Positive = Annotated[float, Field(gt=0)]
NonNegative = Annotated[float, Field(ge=0)]
Count = Annotated[int, Field(ge=0, le=1_000_000)]
PositiveCount = Annotated[int, Field(ge=1, le=1_000_000)]
Seed = Annotated[int, Field(ge=0, le=2**63 - 1)]
