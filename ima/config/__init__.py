"""The config layer: one YAML reader (:mod:`ima.config.yaml`), one validation
(:mod:`ima.config.validate`) and the ranged field types (:mod:`ima.config.types`), shared by
graphs, worlds, robot descriptions, FSM files and every agent's parameters."""

from ima.config.validate import ParamError, fields_of, to_plain, validate
from ima.config.yaml import KeyPath, Located, dotted, read_text, read_yaml

__all__ = [
    "KeyPath",
    "Located",
    "ParamError",
    "dotted",
    "fields_of",
    "read_text",
    "read_yaml",
    "to_plain",
    "validate",
]
