"""Typed configuration files: a dataclass read from a YAML file of its fields with Drake's
`yaml_load_typed` (missing fields keep their defaults), then checked by its own `check()`.

The rules every typed config shares live here too: fields hold their annotated types
(`check_types`) and no number is NaN or infinite (`check_finite`), because NaN passes no
comparison and so slips through every range rule written as `not low <= x <= high`."""

import math
from dataclasses import fields, is_dataclass
from pathlib import Path

import yaml

from sp_drake.errors import ConfigError, SPError

# What Drake's `yaml_load_typed` raises on data of the wrong shape (a list where a mapping
# belongs raises AttributeError, a scalar where a dataclass belongs AssertionError).
SCHEMA_ERRORS = (RuntimeError, ValueError, TypeError, AttributeError, AssertionError, KeyError)


def load_typed_yaml(path, schema, what: str):
    """`schema` from the file at `path`; any problem is a ConfigError naming the file and
    `what` it should hold (e.g. "dataset config"). An empty file is all defaults."""
    from pydrake.common.yaml import yaml_load_typed  # here: the rules below need no Drake

    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
        empty = yaml.safe_load(text) is None
    except (OSError, UnicodeDecodeError) as e:
        raise ConfigError(f"cannot read {what} {path}: {e}") from None
    except yaml.YAMLError as e:
        raise ConfigError(f"{path}: not valid YAML ({str(e).splitlines()[0]})") from None
    try:
        config = schema() if empty else yaml_load_typed(schema=schema, data=text)
    except SCHEMA_ERRORS as e:
        raise ConfigError(f"{path}: does not match the {what} schema: {e}") from None
    try:
        return config.check()
    except SPError as e:
        raise type(e)(f"{path}: {e}") from None


def check_types(config, what: str) -> None:
    """Every plain-typed field (int, float, str, bool, a dataclass) holds its type; an int
    is taken where a float is expected, a bool is never a number. Generic fields (lists,
    tuples) are left to the config's own rules."""
    for f in fields(config):
        if not isinstance(f.type, type):
            continue
        value = getattr(config, f.name)
        number = isinstance(value, (int, float)) and not isinstance(value, bool)
        if f.type is float and number:
            setattr(config, f.name, float(value))
        elif not isinstance(value, f.type) or (f.type is int and not number):
            raise ConfigError(f"{what}: {f.name} {value!r}: expected {f.type.__name__}")


def check_finite(value, name: str) -> None:
    """No NaN or infinity anywhere in a config (its fields, lists and mappings)."""
    if is_dataclass(value):
        for f in fields(value):
            check_finite(getattr(value, f.name), f"{name}.{f.name}" if name else f.name)
    elif isinstance(value, (list, tuple)):
        for i, v in enumerate(value):
            check_finite(v, f"{name}[{i}]")
    elif isinstance(value, dict):
        for k, v in value.items():
            check_finite(v, f"{name}.{k}")
    elif isinstance(value, float) and not math.isfinite(value):
        raise ConfigError(f"{name} {value!r}: expected a finite number")


def expect(ok: bool, name: str, value, expected: str) -> None:
    """One rule of a config: a ConfigError naming the field, its value and what it needs."""
    if not ok:
        raise ConfigError(f"{name} {value!r}: expected {expected}")
