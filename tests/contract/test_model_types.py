"""Contract tests over every registered model type and modality setting (no simulator)."""

import io

import numpy as np
import pytest
import torch

from auginsert.modalities import MODALITIES, input_keys
from auginsert.models import InputScaling, build_model, model_names


def _batch(keys, n=3, seed=0):
    rng = np.random.default_rng(seed)
    full = {
        "left_wrist_rgb": rng.integers(0, 256, (n, 84, 84, 3), dtype=np.uint8),
        "right_wrist_rgb": rng.integers(0, 256, (n, 84, 84, 3), dtype=np.uint8),
        "ft_history": rng.normal(0, 30, (n, 32, 12)).astype(np.float32),
        "proprio": rng.normal(0, 0.3, (n, 14)).astype(np.float32),
    }
    return InputScaling()({k: full[k] for k in keys}, keys)


@pytest.mark.parametrize("kind", model_names())
@pytest.mark.parametrize("modalities", sorted(MODALITIES))
def test_forward_shapes_and_save_load_round_trip(kind, modalities):
    torch.manual_seed(0)
    model = build_model({"type": kind, "modalities": modalities}).eval()
    obs = _batch(input_keys(modalities))  # only the keys the setting needs
    with torch.no_grad():
        out = model(obs)
    assert out.shape == (3, 3) and torch.all(out.abs() <= 1)
    buffer = io.BytesIO()
    torch.save(model.state_dict(), buffer)
    buffer.seek(0)
    clone = build_model({"type": kind, "modalities": modalities}).eval()
    clone.load_state_dict(torch.load(buffer, weights_only=True))
    with torch.no_grad():
        torch.testing.assert_close(clone(obs), out, rtol=0, atol=0)


@pytest.mark.parametrize("kind", model_names())
def test_a_heads_traits_are_what_its_module_implements(kind):
    """What the trainer and the rollout policy read of a head (auginsert.models.head) matches it:
    a chunking head implements ChunkHead and samples (B, horizon, 3); a one-step head has neither."""
    from auginsert.models.head import ChunkHead, HeadTraits

    model = build_model({"type": kind, "modalities": "full"}).eval()
    traits = model.cfg.traits()
    assert isinstance(traits, HeadTraits)
    assert traits.chunked == isinstance(model, ChunkHead)
    assert 1 <= traits.action_steps <= traits.horizon and 1 <= traits.obs_horizon <= traits.horizon
    if traits.chunked:
        obs = _batch(input_keys("full"), n=2 * traits.obs_horizon)
        with torch.no_grad():
            assert model.sample(obs, torch.randn(2, traits.horizon, 3)).shape == (2, traits.horizon, 3)
