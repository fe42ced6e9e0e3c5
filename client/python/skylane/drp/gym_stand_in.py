"""A minimal stand-in for the parts of gym a DRP challenge submission uses, for machines without
gym (Debian packages neither gym nor gymnasium).

The challenge's example policy starts with `import gym` and never uses it; the challenge's scorer
calls gym.make("drp_env:drp-{N}agent_{map}-v2", ...). install() (run by `import skylane.drp`
when `import gym` fails) puts modules `gym`, `gym.envs`, `gym.envs.registration` and
`gym.spaces` into sys.modules offering: `make(id, **kwargs)` (a registered id, or a DRP id with
the "drp_env:" prefix, which goes to skylane.drp.make: that prefix names the reference's
package, which skylane does not install), `register(id, entry_point, kwargs)`, `registry`,
`Env`, and `spaces.Discrete`, `spaces.Box`, `spaces.Tuple`. Anything else of gym is absent
(AttributeError). A real gym, when importable, is always used instead.
"""

import importlib
import sys
import types

import numpy as np

from .. import spaces as _spaces

STAND_IN_MARK = "SKYLANE_GYM_STAND_IN"


class Env:
    """gym.Env: the base class a submission may name; the methods it needs are the env's own."""

    metadata = {}

    def reset(self, *args, **kwargs):
        raise NotImplementedError

    def step(self, action):
        raise NotImplementedError


class Tuple(tuple):
    """gym.spaces.Tuple: a tuple of spaces (also as `.spaces`)."""

    def __new__(cls, spaces):
        return super().__new__(cls, tuple(spaces))

    @property
    def spaces(self):
        return tuple(self)


def box(low, high, shape=None, dtype=np.float32):
    """gym.spaces.Box(low, high[, shape, dtype]); low/high may be arrays (their shape)."""
    if shape is None:
        shape = np.shape(low) if np.ndim(low) else np.shape(high)
    space = _spaces.Box(0.0, 0.0, tuple(shape), dtype)
    space.low = np.broadcast_to(np.asarray(low, dtype=space.dtype), space.shape).copy()
    space.high = np.broadcast_to(np.asarray(high, dtype=space.dtype), space.shape).copy()
    return space


registry = {}


def register(id, entry_point, kwargs=None, **_ignored):  # pylint: disable=redefined-builtin
    """gym.envs.registration.register: remembers the entry point ("module:Class") and kwargs."""
    registry[id] = {"entry_point": entry_point, "kwargs": dict(kwargs or {})}


def make(id, **kwargs):  # pylint: disable=redefined-builtin
    """gym.make: a registered id, with kwargs overriding its registered ones; an id with a
    "module:" prefix imports that module first, except "drp_env:", which is skylane.drp.make."""
    if id.startswith("drp_env:"):
        from . import make as drp_make  # pylint: disable=import-outside-toplevel
        return drp_make(id, **kwargs)
    if ":" in id:
        module, id = id.split(":", 1)
        importlib.import_module(module)
    if id not in registry:
        raise KeyError(f"gym stand-in (skylane.drp): no environment registered as {id!r}")
    spec = registry[id]
    module, _, cls = spec["entry_point"].partition(":")
    args = dict(spec["kwargs"])
    args.update(kwargs)
    return getattr(importlib.import_module(module), cls)(**args)


def is_stand_in(module):
    return bool(getattr(module, STAND_IN_MARK, False))


def install():
    """Installs the stand-in unless `import gym` works; returns True when the stand-in is the
    `gym` in sys.modules (installed now or before), False when a real gym is."""
    current = sys.modules.get("gym")
    if current is not None:
        return is_stand_in(current)
    try:
        importlib.import_module("gym")
        return False
    except ImportError:
        pass
    gym = types.ModuleType("gym", "skylane.drp's minimal gym stand-in (skylane.drp.gym_stand_in)")
    envs = types.ModuleType("gym.envs")
    registration = types.ModuleType("gym.envs.registration")
    space_module = types.ModuleType("gym.spaces")
    registration.register = register
    registration.registry = registry
    registration.make = make
    envs.registration = registration
    envs.register = register
    envs.registry = registry
    envs.make = make
    space_module.Discrete = _spaces.Discrete
    space_module.Box = box
    space_module.Tuple = Tuple
    gym.Env = Env
    gym.make = make
    gym.register = register
    gym.registry = registry
    gym.envs = envs
    gym.spaces = space_module
    for module in (gym, envs, registration, space_module):
        setattr(module, STAND_IN_MARK, True)
    sys.modules.update({"gym": gym, "gym.envs": envs, "gym.envs.registration": registration,
                        "gym.spaces": space_module})
    return True
