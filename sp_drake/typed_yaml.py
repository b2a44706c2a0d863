"""Typed configuration files: a dataclass read from a YAML file of its fields with Drake's
`yaml_load_typed` (missing fields keep their defaults), then checked by its own `check()`."""

from pathlib import Path

from pydrake.common.yaml import yaml_load_typed

from sp_drake.errors import ConfigError


def load_typed_yaml(path, schema, what: str):
    """`schema` from the file at `path`; any problem is a ConfigError naming the file and
    `what` it should hold (e.g. "dataset config")."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
        return yaml_load_typed(schema=schema, data=text).check()
    except (OSError, UnicodeDecodeError) as e:
        raise ConfigError(f"cannot read {what} {path}: {e}") from None
    except (RuntimeError, ValueError, TypeError) as e:
        raise ConfigError(f"{path}: does not match the {what} schema: {e}") from None
