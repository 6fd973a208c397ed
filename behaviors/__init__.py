"""Pure sensory-motor behaviours: reflexes, motor schemas, the basic moves, the arbiter.

No I/O, no sockets, no clocks: agents wrap these, tests call them directly.
"""

from behaviors.arbiter import Arbiter, Rejection
from behaviors.command import STOP, Command, Limits, validate
from behaviors.emergency_stop import emergency_stop
from behaviors.perception import Mounts, Perception
from behaviors.registry import BEHAVIORS, BehaviorSpec, get_behavior

__all__ = [
    "BEHAVIORS",
    "STOP",
    "Arbiter",
    "BehaviorSpec",
    "Command",
    "Limits",
    "Mounts",
    "Perception",
    "Rejection",
    "emergency_stop",
    "get_behavior",
    "validate",
]
