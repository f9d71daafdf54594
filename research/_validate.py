"""A tiny helper shared by the config sections: raise a `ConfigError` that names the key."""

from __future__ import annotations

from research.errors import Refusal


class ConfigError(Refusal, ValueError):
    """A config value is missing, misspelt, of the wrong type or out of range."""


def require(condition: bool, key: str, message: str) -> None:
    """Raise `ConfigError` for `key` (a dotted path such as 'train.lr') unless `condition` holds."""
    if not condition:
        raise ConfigError(f"config key '{key}': {message}")
