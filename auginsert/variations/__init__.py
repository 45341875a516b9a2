"""Task variations (paper §III-C, Table I): registry API, kinds, and variation sets.

``register(name, kind=..., tags=..., params=...)`` registers a kind; ``get``, ``names`` and
``build(entry)`` look kinds up and turn a config entry into a ready variation. The kinds live in
``pose.py`` (grasp), ``physical.py`` (shape, body, generic model attribute), ``visual.py`` (floor,
colour, lighting, camera) and ``sensor.py`` (sensor noise, generic observation noise), imported
here so that they register.
"""

from auginsert.variations import physical, pose, sensor, visual  # noqa: F401, E402  (registration)
from auginsert.variations.base import (
    RUNTIME,
    STRUCTURAL,
    Variation,
    VariationSet,
    build,
    get,
    names,
    params_from_dict,
    register,
)

__all__ = [
    "RUNTIME", "STRUCTURAL", "Variation", "VariationSet", "build", "get", "names", "params_from_dict", "register",
]  # fmt: skip
