"""Finding a map by file path or shipped name; one loaded Map per name (worlds share it)."""

import os

from . import _core

_PACKAGED = os.path.join(os.path.dirname(os.path.abspath(__file__)), "maps")
_CACHE = {}


def load_map(name_or_path):
    """A map file, or a shipped map's name ("near-grid9", "aoba18", "near-grid20", "aoba43").

    Names are looked up in $SKYLANE_MAPS_DIR, then in the installed package's maps/ folder, then
    in the source tree's maps/ folder. Raises ValueError naming the file when it cannot be read.
    """
    if isinstance(name_or_path, _core.Map):
        return name_or_path
    key = str(name_or_path)
    if key in _CACHE:
        return _CACHE[key]
    path = key
    packaged = os.path.join(_PACKAGED, key + ".json")
    if not os.path.exists(key) and not os.environ.get("SKYLANE_MAPS_DIR") and \
            os.path.exists(packaged):
        path = packaged
    loaded = _core.Map.load(path)
    _CACHE[key] = loaded
    return loaded
