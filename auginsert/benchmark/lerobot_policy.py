"""A LeRobot-trained policy as a benchmark policy, served from the LeRobot environment.

Runs in ``.venv-lerobot`` (``make setup-lerobot``), next to ``policy_server.py``, which loads it
by module name when run by its path (this folder is then on ``sys.path``); it imports nothing of
auginsert::

    python -m auginsert.benchmark --envs 1 --episodes 20 --name lerobot_act --policy-cmd \\
      ".venv-lerobot/bin/python auginsert/benchmark/policy_server.py --policy lerobot_policy:make \\
       --kwargs '{\\"path\\": \\"outputs/train/act/checkpoints/last/pretrained_model\\"}'"

The checkpoint is a ``pretrained_model`` folder of ``lerobot-train`` on a dataset exported by
:mod:`auginsert.export.lerobot_dataset`; its saved pre- and post-processors normalise the inputs
and unnormalise the actions as in training. The observations arrive as the benchmark gives them
and become the export's features: the wrist images (B, 84, 84, 3) uint8 ->
``observation.images.*`` (B, 3, 84, 84) float in [0, 1], ``proprio`` -> ``observation.state``,
``ft_history`` (B, 32, 12) -> ``observation.environment_state`` (B, 384).

LeRobot's ACT and Diffusion keep one action queue for the whole batch, so the policy refuses a
batch of more than one env (run the benchmark with ``--envs 1``); ``reset`` clears the queue and
seeds torch with the episode's seed.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

TASK = "insert the peg into the hole"
IMAGES = {"left_wrist_rgb": "observation.images.left_wrist", "right_wrist_rgb": "observation.images.right_wrist"}


class LeRobotPolicy:
    """A ``lerobot-train`` checkpoint (any policy type LeRobot registers) behind the benchmark's protocol."""

    modalities = "full"

    def __init__(self, path: str, device: str = "cpu") -> None:
        import torch
        from lerobot.configs.policies import PreTrainedConfig
        from lerobot.policies.factory import get_policy_class, make_pre_post_processors

        self.torch = torch
        config = PreTrainedConfig.from_pretrained(path)
        config.device = device
        self.policy = get_policy_class(config.type).from_pretrained(path, config=config)
        self.policy.eval()
        self.pre, self.post = make_pre_post_processors(
            config, pretrained_path=path, preprocessor_overrides={"device_processor": {"device": device}}
        )
        self.features = set(config.input_features)

    def reset(self, episode: int, seed: int | None = None) -> None:
        self.policy.reset()
        if seed is not None:
            self.torch.manual_seed(seed)

    def act(self, observations: Mapping[str, np.ndarray], episodes: Sequence[int]) -> np.ndarray:
        torch = self.torch
        if len(episodes) != 1:
            raise ValueError(
                f"a batch of {len(episodes)} envs: LeRobot keeps one action queue per batch; run with --envs 1"
            )
        batch = {feature: torch.from_numpy(np.ascontiguousarray(observations[key])).permute(0, 3, 1, 2).float() / 255.0
                 for key, feature in IMAGES.items()}  # fmt: skip
        batch["observation.state"] = torch.from_numpy(observations["proprio"]).float()
        batch["observation.environment_state"] = torch.from_numpy(observations["ft_history"].reshape(1, -1)).float()
        batch = {k: v for k, v in batch.items() if k in self.features}
        batch["task"] = [TASK]
        with torch.inference_mode():
            action = self.post(self.policy.select_action(self.pre(batch)))
        return action.detach().cpu().numpy().astype(np.float64)  # the benchmark clips to [-1, 1] and counts


def make(path: str, device: str = "cpu") -> LeRobotPolicy:
    """The factory ``policy_server.py --policy lerobot_policy:make`` calls."""
    return LeRobotPolicy(path, device)
