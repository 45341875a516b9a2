"""Input scaling of observations for the policy (saved in every checkpoint).

Two layers, applied in this order by :class:`InputScaling`:

1. **Unit scaling** (fixed). The authors divide force by 100 and torque by 2 and clip to +-1, which
   saturates torques between 2 and 6 N m although the failure limit is 6 N m. Ours divides by the
   failure limits (100 N, 6 N m) and clips at +-2, so the whole failure range and a margin beyond it
   stay visible. Images become (B, 3, H, W) float in [0, 1]. Proprioception keeps world-frame metres
   and unit quaternions, but both eef positions are taken relative to ``proprio_origin_m`` (the
   insertion point): under bf16 autocast a raw height of 0.62 m is rounded to 3.9 mm steps.
2. **Dataset-statistics normalisation** (``stats``, per channel, as robomimic's obs normalisation,
   LeRobot's MEAN_STD and diffusion_policy's LinearNormalizer): ``(x - mean) / std`` of the
   unit-scaled ``ft_history`` (12 channels, over every history row) and ``proprio`` (14), computed
   on the training split a run trains on (canonical replays and the k copies it samples) and
   clipped to +-``norm_clip``. After unit scaling alone these inputs barely vary between samples
   (lateral forces +-0.1 N, quaternions constant), so the model learned from them 70-280x slower
   than from images. A std is never below :data:`STD_FLOOR` (physical units: 0.1 N, 0.01 N m,
   1 mm, 0.01 of a quaternion component), so a channel that is constant in training (the
   quaternions, torque about the insertion axis) is not amplified into noise. Stats come from
   training data only: an evaluation condition's sensor noise stays visible (and is clipped).

The authors' scaling, :data:`AUTHORS` (``train.input_scaling: authors``, with ``normalize: false``):
forces / 100 and torques / 2 clipped to +-1, raw world-frame proprio, no statistics; images as ours.
Under bf16 autocast its raw eef heights (0.62 m) round to 3.9 mm steps: train it in fp32.

Checkpoint format (``as_dict``): ``version`` 2 has ``normalize`` and ``stats`` (key -> ``mean``,
``std`` lists); a version-2 checkpoint that normalises must carry finite stats, with positive stds,
for every normalised key its model reads (``require``). Checkpoints without ``version`` are the
older format: no normalisation, and without ``proprio_origin_m`` raw proprio positions.
"""

from __future__ import annotations

import dataclasses
import functools
from collections.abc import Mapping

import numpy as np
import torch

from auginsert.config import FT_STD_MODES
from auginsert.utils.device import to_device

VERSION = 2
NORMALIZED_KEYS = {"ft_history": 12, "proprio": 14}  # key -> channels (last axis)
# Smallest std per channel, in the unit-scaled inputs: 0.1 N / 100 N, 0.01 N m / 6 N m; 1 mm, 0.01.
_FT_FLOOR = [0.1 / 100.0] * 3 + [0.01 / 6.0] * 3
_PROPRIO_FLOOR = [1e-3] * 3 + [1e-2] * 4
STD_FLOOR = {"ft_history": tuple(_FT_FLOOR * 2), "proprio": tuple(_PROPRIO_FLOOR * 2)}
FORCE_CHANNELS, TORQUE_CHANNELS = (0, 1, 2, 6, 7, 8), (3, 4, 5, 9, 10, 11)  # of an F/T row, both arms


@dataclasses.dataclass(frozen=True)
class InputScaling:
    """Attributes:
    force_n: force divisor (N).
    torque_nm: torque divisor (N m).
    clip: bound of the unit-scaled F/T.
    image: image divisor.
    proprio_origin_m: world point (m) subtracted from both eef positions of ``proprio``.
    normalize: apply ``stats`` (False: unit scaling only, e.g. the older format or an ablation).
    stats: key -> {"mean": per-channel tuple, "std": per-channel tuple} of the unit-scaled inputs.
    norm_clip: bound of the normalised values.
    version: checkpoint format (see the module docstring).
    """

    force_n: float = 100.0
    torque_nm: float = 6.0
    clip: float = 2.0
    image: float = 255.0
    proprio_origin_m: tuple[float, float, float] = (0.0, 0.0, 0.625)
    normalize: bool = False
    stats: Mapping[str, Mapping[str, tuple[float, ...]]] = dataclasses.field(default_factory=dict)
    norm_clip: float = 5.0
    version: int = VERSION

    def __post_init__(self) -> None:
        for key, entry in self.stats.items():
            if key not in NORMALIZED_KEYS or set(entry) != {"mean", "std"}:
                raise ValueError(f"scaling stats: entry {key!r} must be one of {sorted(NORMALIZED_KEYS)} "
                                 f"with exactly 'mean' and 'std', got {sorted(entry)}")  # fmt: skip
            mean, std = np.asarray(entry["mean"], float), np.asarray(entry["std"], float)
            n = NORMALIZED_KEYS[key]
            if mean.shape != (n,) or std.shape != (n,):
                raise ValueError(
                    f"scaling stats of {key!r}: mean and std need {n} channels, got {mean.shape}, {std.shape}"
                )
            if not (np.isfinite(mean).all() and np.isfinite(std).all() and (std > 0).all()):
                raise ValueError(f"scaling stats of {key!r} are not finite with positive std: mean {mean}, std {std}")

    def __call__(
        self, obs: Mapping[str, np.ndarray | torch.Tensor], keys: tuple[str, ...], device: torch.device | None = None
    ) -> dict[str, torch.Tensor]:
        """Batched observations (B, ...) -> scaled float32 tensors of the requested keys on ``device``.

        Each observation travels to ``device`` as it is (images as uint8, a quarter of their float
        size) and is scaled there; ``device`` None keeps a tensor where it is and puts an array on
        the CPU. To a CUDA device an array is copied through pinned memory without blocking, so the
        next batch can be sampled while the GPU computes.
        """
        out = {}
        for key in keys:
            x = to_device(obs[key], device)
            if key.endswith("_rgb"):
                out[key] = x.permute(0, 3, 1, 2).float() / self.image
                continue
            constants = self._constants_on(x.device)
            if key == "ft_history":
                x = (x.float() / constants["ft_divisor"]).clamp(-self.clip, self.clip)
            elif key == "proprio":
                x = x.float() - constants["proprio_origin"]
            else:
                x = x.float()
            if self.normalize and key in self.stats:
                mean, std = constants[key]
                x = ((x - mean) / std).clamp(-self.norm_clip, self.norm_clip)
            out[key] = x
        return out

    @functools.cached_property
    def _constants(self) -> dict:
        """The tensors of the scaling, built once per instance (``__call__`` runs every training step)."""
        out = {
            "ft_divisor": torch.tensor([self.force_n] * 3 + [self.torque_nm] * 3, dtype=torch.float32).repeat(2),
            "proprio_origin": torch.tensor([*self.proprio_origin_m, 0.0, 0.0, 0.0, 0.0] * 2),  # quaternions stay
        }
        for key, entry in self.stats.items():
            out[key] = tuple(torch.tensor(entry[s], dtype=torch.float32) for s in ("mean", "std"))
        return out

    @functools.cached_property
    def _constants_by_device(self) -> dict[torch.device, dict]:
        return {}

    def _constants_on(self, device: torch.device) -> dict:
        """:attr:`_constants` on ``device``, copied there once per instance and device."""
        if device.type == "cpu":
            return self._constants
        if device not in self._constants_by_device:
            self._constants_by_device[device] = {
                k: tuple(t.to(device) for t in v) if isinstance(v, tuple) else v.to(device)
                for k, v in self._constants.items()
            }
        return self._constants_by_device[device]

    def fitted(self, samples: Mapping[str, np.ndarray], ft_std: str = "channel") -> InputScaling:
        """This scaling, normalising with the per-channel statistics of ``samples`` (raw observations,
        sample axis first) for each of its keys in :data:`NORMALIZED_KEYS`.

        ``ft_std="quantity"``: every F/T force channel gets one std, the root mean square of the six
        force channels' stds, and every torque channel that of the six torques (means stay per
        channel), so F/T channels keep their relative size as under the authors' fixed divisors
        instead of a near-constant channel being magnified (``"channel"``, the default)."""
        if ft_std not in FT_STD_MODES:
            raise ValueError(f"ft_std must be 'channel' or 'quantity', got {ft_std!r}")
        unit = dataclasses.replace(self, normalize=False, stats={})
        stats = {}
        for key in sorted(set(samples) & set(NORMALIZED_KEYS)):
            if len(samples[key]) == 0:
                raise ValueError(f"no samples of {key!r} to compute normalisation statistics from")
            x = unit({key: samples[key]}, (key,))[key].double().numpy().reshape(-1, NORMALIZED_KEYS[key])
            std = x.std(axis=0)
            if key == "ft_history" and ft_std == "quantity":
                for group in (FORCE_CHANNELS, TORQUE_CHANNELS):
                    std[list(group)] = np.sqrt(np.mean(std[list(group)] ** 2))
            std = np.maximum(std, STD_FLOOR[key])
            stats[key] = {"mean": tuple(x.mean(axis=0).tolist()), "std": tuple(std.tolist())}
        return dataclasses.replace(self, normalize=True, stats=stats)

    def require(self, keys: tuple[str, ...]) -> None:
        """Raise ValueError unless every normalised key among ``keys`` has stats (when normalising)."""
        missing = [k for k in keys if k in NORMALIZED_KEYS and k not in self.stats]
        if self.normalize and missing:
            raise ValueError(f"scaling normalises inputs but has no statistics for {missing}")

    def as_dict(self) -> dict:
        """For the checkpoint (plain lists and floats)."""
        values = dataclasses.asdict(self)
        values["stats"] = {k: {s: list(v) for s, v in entry.items()} for k, entry in self.stats.items()}
        return values

    @classmethod
    def from_dict(cls, values: Mapping) -> InputScaling:
        """From a checkpoint's ``scaling``. Without ``version`` it is the older format: no normalisation
        and, where ``proprio_origin_m`` is missing too, raw proprio positions."""
        values = dict(values)
        if "version" not in values:
            if "normalize" in values or "stats" in values:
                raise ValueError("scaling has normalisation fields but no 'version': not a format auginsert wrote")
            values = {"proprio_origin_m": (0.0, 0.0, 0.0), **values, "version": 1}
        elif values["version"] != VERSION:
            raise ValueError(f"scaling version {values['version']!r} is unknown (this auginsert writes {VERSION})")
        elif "normalize" not in values or "stats" not in values:
            raise ValueError("scaling of version 2 lacks 'normalize' or 'stats'")
        stats = {k: {s: tuple(v) for s, v in entry.items()} for k, entry in values.pop("stats", {}).items()}
        fields = {k: tuple(v) if isinstance(v, list) else v for k, v in values.items()}
        return cls(**fields, stats=stats)


# The authors' robomimic scaling (the authors' code: ForceTorqueModality; proprio unnormalised).
AUTHORS = InputScaling(force_n=100.0, torque_nm=2.0, clip=1.0, proprio_origin_m=(0.0, 0.0, 0.0))
