"""Policy models. The policy interface, written once:

Observations (one dict per batch, keys as the env returns them, batch first; ``InputScaling``
maps them to model inputs and is saved in the checkpoint):

* ``left_wrist_rgb``, ``right_wrist_rgb``: uint8 (B, 84, 84, 3), upright -> float32
  (B, 3, 84, 84) in [0, 1];
* ``ft_history``: float32 (B, 32, 12), oldest row first, [left F, left T, right F, right T] in
  each sensor frame, N and N m -> divided by (100 N, 6 N m) and clipped to +-2;
* ``proprio``: float32 (B, 14), [left pos (m), left quat xyzw, right pos, right quat] -> positions
  minus the insertion point (0, 0, 0.625) m, quaternions as they are;
* then ``ft_history`` and ``proprio`` are normalised per channel, ``(x - mean) / std`` clipped to
  +-5, by the statistics of the run's training split stored in the checkpoint's ``scaling``
  (``auginsert.models.scaling``; older checkpoints have none and skip this step).

Action: float32 (B, 3) in [-1, 1], world-frame delta of the peg arm's target, 3 mm per unit
(x, y = insertion axis toward the hole, z up). Modality ablations (``modalities``, the table
:mod:`auginsert.modalities`): ``full``, ``no_vision`` (F/T tokens only), ``no_touch`` (image tokens
only), ``no_prop`` (no proprio MLP), ``vision_only``; a removed modality's keys are not needed and
nothing is computed for them.
"""

from auginsert.models import act, diffusion, perceiver  # noqa: F401  (registration)
from auginsert.models.perceiver import PerceiverBC, PerceiverBCConfig, PerceiverEncoder, parameter_count
from auginsert.models.policy import TorchPolicy, load_checkpoint, load_policy  # noqa: E402  (after registration)
from auginsert.models.registry import build_model, model_config, model_names
from auginsert.models.scaling import InputScaling

__all__ = [
    "InputScaling", "PerceiverBC", "PerceiverBCConfig", "PerceiverEncoder", "build_model", "TorchPolicy",
    "load_checkpoint", "load_policy", "model_config", "model_names", "parameter_count",
]  # fmt: skip
