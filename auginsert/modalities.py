"""The modality table shared by models, train, evaluate, the workflow and figures (paper §VI-C).

One row per modality setting: the inputs it uses and its display name. An input is ``vision``
(both wrist images), ``touch`` (the F/T history) or ``prop`` (proprioception); :data:`INPUT_KEYS`
names the observation keys each reads (``auginsert.dataset.OBS_SHAPES``). Everything else is
derived from here: the model's token and feature branches, the observation keys a run loads and
renders (:func:`input_keys`), the ``modalities`` wildcard, the check of ``experiments.*.modalities``
and the figure order and labels.
"""

from __future__ import annotations

# setting -> inputs it uses; the row order is the figure order
MODALITIES = {
    "full": ("vision", "touch", "prop"),
    "no_vision": ("touch", "prop"),
    "no_touch": ("vision", "prop"),
    "no_prop": ("vision", "touch"),
    "vision_only": ("vision",),
}
LABELS = {"full": "Full", "no_vision": "No Vision", "no_touch": "No Touch", "no_prop": "No Prop",
          "vision_only": "Vision Only"}  # fmt: skip
# input -> observation keys it reads (env and dataset key names)
INPUT_KEYS = {"vision": ("left_wrist_rgb", "right_wrist_rgb"), "touch": ("ft_history",), "prop": ("proprio",)}
NAMES = tuple(MODALITIES)


def check(setting: str, key: str) -> None:
    """Raise ValueError unless ``setting`` is a modality setting (``key`` names the config field)."""
    if setting not in MODALITIES:
        raise ValueError(f"{key} must be one of {', '.join(NAMES)}, got {setting!r}")


def inputs(setting: str) -> tuple[str, ...]:
    """The inputs (``vision``, ``touch``, ``prop``) a setting uses."""
    check(setting, "modalities")
    return MODALITIES[setting]


def input_keys(setting: str) -> tuple[str, ...]:
    """Observation keys a modality setting needs (rendering can be skipped without images)."""
    return tuple(k for m in inputs(setting) for k in INPUT_KEYS[m])


def wildcard() -> str:
    """The regular expression of the ``modalities`` wildcard."""
    return "|".join(NAMES)
