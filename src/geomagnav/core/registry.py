"""Navigators by name: ``name -> "module:Class"``, imported on first use (Gymnasium's ``register``).

The built-in navigators are listed in `BUILTIN`, so ``get_navigator("attention-dr")`` works from a
bare import and loads only the module it needs. A plugin registers in one of two ways:

- ``register("my-nav", "mypkg.nav:MyNav")`` (or ``register("my-nav", MyNav)``, or
  ``@register("my-nav")`` on the class) at import time;
- an entry point in the group ``geomagnav.navigators`` of its package metadata::

      [project.entry-points."geomagnav.navigators"]
      my-nav = "mypkg.nav:MyNav"

A class is any navigator type with a ``Params`` model (`geomagnav.navigators.Navigator`); the
registry sets its ``name`` when it is first loaded.
"""

from __future__ import annotations

import importlib
from importlib import metadata
from typing import Any

import numpy as np
from pydantic import ValidationError

from geomagnav.core.config import validate_file_table, validation_message
from geomagnav.core.errors import ConfigError

__all__ = ["ENTRY_POINT_GROUP", "BUILTIN", "register", "available_navigators", "navigator_class",
           "get_navigator"]

ENTRY_POINT_GROUP = "geomagnav.navigators"

BUILTIN: dict[str, str] = {
    "gradient-2d": "geomagnav.navigators.gradient:Gradient2D",
    "evolutionary": "geomagnav.navigators.evolutionary:Evolutionary",
    "broyden": "geomagnav.navigators.broyden:Broyden",
    "signature": "geomagnav.navigators.signature:Signature",
    "mpc": "geomagnav.navigators.mpc:MPC",
    "oracle": "geomagnav.navigators.oracle:Oracle",
    "attention-dr": "geomagnav.learning.navigators:AttentionDR",
    "attention-dr-paper": "geomagnav.learning.navigators:AttentionDRPaper",
    "ta-lstm-only": "geomagnav.learning.navigators:TALSTMOnly",
    "lstm-no-attention": "geomagnav.learning.navigators:LSTMNoAttention",
    "mle-gate": "geomagnav.learning.navigators:MLEGate",
    "inclination-only": "geomagnav.navigators.inclination:InclinationOnly",
    "td3-gradient": "geomagnav.learning.rl_navigators:TD3Gradient",
    "distilled": "geomagnav.learning.rl_navigators:Distilled",
    "ppo-lstm": "geomagnav.learning.rl_navigators:PPOLSTM",
}

_ENTRIES: dict[str, str | type] = dict(BUILTIN)
_CLASSES: dict[str, type] = {}
_plugins_read = False


def _read_plugins() -> None:
    """Add the entry points of group ``geomagnav.navigators`` (once; built-ins win a clash)."""
    global _plugins_read
    if _plugins_read:
        return
    _plugins_read = True
    for ep in metadata.entry_points(group=ENTRY_POINT_GROUP):
        _ENTRIES.setdefault(ep.name, ep.value)


def register(name: str, entry_point: str | type | None = None):
    """Register ``entry_point`` (``"module:Class"`` or a class) under ``name``.

    Without ``entry_point`` this is a class decorator. Registering a name twice with different
    targets is an error.
    """
    if entry_point is None:
        def deco(cls: type) -> type:
            register(name, cls)
            return cls
        return deco
    if not name or not isinstance(name, str):
        raise ValueError(f"navigator name must be a non-empty string, got {name!r}")
    if isinstance(entry_point, str):
        module, sep, attr = entry_point.partition(":")
        if not (module and sep and attr.isidentifier()):
            raise ValueError(f"entry point {entry_point!r} must be 'module:Class'")
    previous = _ENTRIES.get(name)
    if previous is not None and previous != entry_point and _CLASSES.get(name) is not entry_point:
        raise ValueError(f"navigator name {name!r} is already registered")
    _ENTRIES[name] = entry_point
    if isinstance(entry_point, type):
        _bind(name, entry_point)
    return entry_point


def _bind(name: str, cls: type) -> type:
    if not hasattr(cls, "Params") or not callable(getattr(cls, "step", None)):
        raise ConfigError(f"navigator {name!r} ({cls.__qualname__}) is not a Navigator class")
    own = cls.__dict__.get("name", "")
    if own and own != name:
        raise ValueError(f"{cls.__qualname__} is already registered as {own!r}")
    cls.name = name
    _CLASSES[name] = cls
    return cls


def available_navigators() -> tuple[str, ...]:
    """Registered navigator names (built-ins, `register` calls and entry points), sorted."""
    _read_plugins()
    return tuple(sorted(_ENTRIES))


def navigator_class(name: str) -> type:
    """The class registered as ``name``, imported on first use; `ConfigError` if unknown."""
    if name in _CLASSES:
        return _CLASSES[name]
    _read_plugins()
    target = _ENTRIES.get(name)
    if target is None:
        raise ConfigError(f"unknown navigator {name!r}; available: {', '.join(available_navigators())}")
    if isinstance(target, type):
        return _bind(name, target)
    module, _, attr = target.partition(":")
    try:
        cls = getattr(importlib.import_module(module), attr)
    except (ImportError, AttributeError) as err:
        raise ConfigError(f"navigator {name!r} cannot be loaded from {target!r} ({err})") from None
    return _bind(name, cls)


def get_navigator(name: str, params: dict[str, Any] | None = None,
                  rng: np.random.Generator | None = None, where: str = "") -> Any:
    """Build the navigator ``name`` with validated ``params`` (a ``[methods.<name>]`` table).

    ``rng`` is the navigator's own Generator (the mission's ``"navigator"`` stream); None means
    ``default_rng(0)``. ``where`` prefixes error messages (e.g. the scenario file).
    """
    cls = navigator_class(name)
    try:
        p = validate_file_table(cls.Params, params or {})
    except ValidationError as err:
        raise ConfigError(validation_message(err, where, f"methods.{name}")) from None
    return cls(p, rng)
