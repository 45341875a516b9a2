"""The chunking heads (diffusion, ACT): schedules, chunk shapes, config checks, queues and ensembling."""

import numpy as np
import pytest
import torch

from auginsert.modalities import input_keys
from auginsert.models import InputScaling, build_model, model_config
from auginsert.models.policy import ChunkPolicy, TorchPolicy, make_policy, with_execution

TINY = {"type": "perceiver_diffusion", "dim": 32, "heads": 4, "latents": 4, "latent_depth": 1,
        "head_hidden": [16, 8, 32, 16], "down_dims": [16, 32], "groups": 4, "step_embed": 16, "horizon": 8,
        "action_steps": 3, "modalities": "no_vision"}  # fmt: skip


def _obs(n, seed=0):
    rng = np.random.default_rng(seed)
    return {"ft_history": rng.normal(0, 30, (n, 32, 12)).astype(np.float32),
            "proprio": rng.normal(0, 0.3, (n, 14)).astype(np.float32)}  # fmt: skip


def test_the_reference_schedule_comes_from_diffusers():
    model = build_model({**TINY, "horizon": 16, "action_steps": 8})
    train, sample = model.noise_scheduler.config, model.sampler.config
    assert type(model.noise_scheduler).__name__ == "DDPMScheduler" and type(model.sampler).__name__ == "DDIMScheduler"
    for cfg in (train, sample):
        assert cfg.num_train_timesteps == 100 and cfg.beta_schedule == "squaredcos_cap_v2"
        assert cfg.prediction_type == "epsilon" and cfg.clip_sample and cfg.clip_sample_range == 1.0
    assert model.sampler.timesteps.tolist() == [84, 72, 60, 48, 36, 24, 12, 0]  # leading, the reference's
    trailing = build_model({**TINY, "horizon": 16, "action_steps": 8, "timestep_spacing": "trailing"})
    assert trailing.sampler.timesteps.tolist() == [99, 87, 74, 61, 49, 37, 24, 11]  # starts from pure noise
    assert not any(isinstance(m, torch.nn.modules.batchnorm._BatchNorm) for m in model.modules())
    assert any(isinstance(m, torch.nn.GroupNorm) for m in model.unet.modules())


def test_a_loss_per_chunk_and_chunks_in_the_action_range():
    torch.manual_seed(0)
    model = build_model(TINY)
    obs = InputScaling()(_obs(5), input_keys("no_vision"))
    actions = torch.rand(5, 8, 3) * 2 - 1
    loss = model.training_loss(obs, actions)
    assert loss.shape == () and loss.item() > 0
    loss.backward()
    assert all(p.grad is not None for p in model.unet.parameters())
    g1, g2 = torch.Generator().manual_seed(3), torch.Generator().manual_seed(3)
    assert model.training_loss(obs, actions, g1).item() == model.training_loss(obs, actions, g2).item()
    with torch.no_grad():
        chunks = model.sample(obs, torch.randn(5, 8, 3))
    assert chunks.shape == (5, 8, 3) and chunks.abs().max() <= 1


@pytest.mark.parametrize(
    ("over", "message"),
    [({"action_steps": 9}, "action_steps"), ({"horizon": 7}, "divisible by 2"), ({"down_dims": [16, 30]}, "groups"),
     ({"inference_steps": 101}, "inference_steps"), ({"max_pad": 8}, "max_pad"),
     ({"timestep_spacing": "uniform"}, "timestep_spacing")],
)  # fmt: skip
def test_bad_head_settings_are_refused_by_name(over, message):
    with pytest.raises(ValueError, match=message):
        model_config({**TINY, **over})


def _policy(seed=0):
    torch.manual_seed(seed)
    return make_policy(build_model(TINY), InputScaling(), input_keys("no_vision"), bf16=False)


def test_a_chunk_policy_executes_action_steps_of_each_chunk_and_restarts_with_the_episode():
    policy = _policy()
    assert isinstance(policy, ChunkPolicy) and isinstance(make_policy(torch.nn.Identity(), InputScaling(), (), False),
                                                         TorchPolicy)  # fmt: skip
    sampled = []
    real = policy.model.sample
    policy.model.sample = lambda obs, noise: sampled.append(len(noise)) or real(obs, noise)
    obs = _obs(2)
    first = [policy.act(obs, [0, 1], [t, t]) for t in range(7)]  # a chunk at steps 0, 3, 6
    assert sampled == [2, 2, 2] and all(a.shape == (2, 3) for a in first)
    again = [policy.act(obs, [0, 1], [t, t]) for t in range(7)]  # step 0 empties the queues: the same actions
    np.testing.assert_array_equal(np.stack(first), np.stack(again))
    with pytest.raises(TypeError, match="act"):
        policy(obs)


def test_an_episodes_noise_does_not_depend_on_its_batch():
    obs = _obs(3)
    together = _policy().act(obs, [0, 1, 2], [0, 0, 0])
    alone = _policy().act({k: v[[1]] for k, v in obs.items()}, [1], [0])
    np.testing.assert_allclose(alone[0], together[1], atol=1e-5)  # same noise; the batch changes only rounding
    assert not np.allclose(together[0], together[1])


def test_two_observations_condition_the_chunk_and_execution_starts_at_the_current_step():
    torch.manual_seed(0)
    two = build_model({**TINY, "obs_horizon": 2})
    assert two.condition(InputScaling()(_obs(6), input_keys("no_vision"))).shape == (
        3,
        2 * two.encoder.feature_dim,
    )  # (B * 2, ...) inputs -> (B, 2 F)
    policy = make_policy(two, InputScaling(), input_keys("no_vision"), bf16=False)
    seen, chunks = [], []
    real = two.sample

    def sample(obs, noise):
        seen.append(obs["proprio"].clone())
        chunks.append(real(obs, noise))
        return chunks[-1]

    two.sample = sample
    frames = [_obs(1, seed=t) for t in range(5)]
    out = [policy.act(frames[t], [0], [t]) for t in range(5)]  # chunks at steps 0 and 3
    assert len(seen) == 2 and seen[0].shape == (2, 14)
    scale = InputScaling()
    first = scale(frames[0], input_keys("no_vision"))["proprio"][0]
    torch.testing.assert_close(seen[0][0], first)  # at the start: the first observation twice
    torch.testing.assert_close(seen[0][1], first)
    torch.testing.assert_close(seen[1][0], scale(frames[2], input_keys("no_vision"))["proprio"][0])  # t - 1, t
    torch.testing.assert_close(seen[1][1], scale(frames[3], input_keys("no_vision"))["proprio"][0])
    np.testing.assert_allclose(np.stack(out[:3])[:, 0], chunks[0][0, 1:4].numpy(), atol=1e-6)  # from index 1
    with pytest.raises(ValueError, match="obs_horizon"):
        model_config({**TINY, "obs_horizon": 7})  # 3 executed + 6 past > horizon 8


TINY_ACT = {"type": "perceiver_act", "dim": 32, "heads": 4, "latents": 4, "latent_depth": 1,
            "head_hidden": [16, 8, 32, 16], "horizon": 6, "action_steps": 6, "cvae_layers": 1,
            "modalities": "no_vision"}  # fmt: skip


@pytest.mark.parametrize("cvae", [True, False])
def test_act_trains_on_l1_and_kl_and_acts_deterministically(cvae):
    torch.manual_seed(0)
    model = build_model({**TINY_ACT, "cvae": cvae})
    obs = InputScaling()(_obs(4), input_keys("no_vision"))
    actions = torch.rand(4, 6, 3) * 2 - 1
    loss = model.training_loss(obs, actions)
    loss.backward()
    assert loss.shape == () and loss.item() > 0 and model.queries.grad is not None
    if cvae:
        assert model.to_style.weight.grad is not None
    else:
        assert not hasattr(model, "to_style")
    model.eval()
    with torch.no_grad():
        chunks = model.sample(obs)
        assert chunks.shape == (4, 6, 3) and chunks.abs().max() <= 1
        torch.testing.assert_close(model.sample(obs), chunks, rtol=0, atol=0)  # style at its prior mean
    g1, g2 = torch.Generator().manual_seed(1), torch.Generator().manual_seed(1)
    assert model.training_loss(obs, actions, g1).item() == model.training_loss(obs, actions, g2).item()


def test_act_with_mask_pad_ignores_the_padded_targets_in_the_l1_and_the_cvae():
    torch.manual_seed(0)
    obs = InputScaling()(_obs(4), input_keys("no_vision"))
    actions = torch.rand(4, 6, 3) * 2 - 1
    is_pad = torch.zeros(4, 6, dtype=torch.bool)
    is_pad[0, 3:], is_pad[2, 5:] = True, True
    other = actions.clone()
    other[is_pad] = -actions[is_pad]  # other targets where the chunks are padding

    def loss(model, targets):
        return model.training_loss(obs, targets, torch.Generator().manual_seed(2), is_pad=is_pad).item()

    masked = build_model({**TINY_ACT, "mask_pad": True}).eval()  # eval: no dropout
    assert loss(masked, actions) == loss(masked, other)
    plain = build_model({**TINY_ACT, "mask_pad": False}).eval()
    plain.load_state_dict(masked.state_dict())
    assert loss(plain, actions) != loss(plain, other)
    unmasked = plain.training_loss(obs, actions, torch.Generator().manual_seed(2)).item()
    assert loss(plain, actions) == unmasked  # without mask_pad is_pad changes nothing
    # masked steps count as zeros in the mean, as ACT's (all_l1 * ~is_pad).mean()
    with torch.no_grad():
        nocvae = build_model({**TINY_ACT, "cvae": False, "mask_pad": True}).eval()
        pred = nocvae.decode(nocvae.memory(obs, None))
        expected = ((pred - actions).abs() * ~is_pad[..., None]).sum() / actions.numel()
        torch.testing.assert_close(nocvae.training_loss(obs, actions, is_pad=is_pad), expected)


def test_act_settings_are_checked_by_name():
    with pytest.raises(ValueError, match="action_steps"):
        model_config({**TINY_ACT, "action_steps": 7})
    with pytest.raises(ValueError, match="dropout"):
        model_config({**TINY_ACT, "dropout": 1.0})


def test_temporal_ensembling_averages_every_chunk_covering_the_step_oldest_weighted_most():
    torch.manual_seed(0)
    model = build_model({**TINY_ACT, "ensemble_m": 0.5}).eval()
    policy = make_policy(model, InputScaling(), input_keys("no_vision"), bf16=False)
    assert policy.ensemble
    obs = [_obs(1, seed=t) for t in range(3)]
    with torch.no_grad():
        chunks = [model.sample(InputScaling()(o, input_keys("no_vision")))[0].numpy() for o in obs]
    got = [policy.act(o, [7], [t])[0] for t, o in enumerate(obs)]
    np.testing.assert_allclose(got[0], chunks[0][0], atol=1e-6)
    w = np.exp(-0.5 * np.arange(3))
    np.testing.assert_allclose(got[1], (w[0] * chunks[0][1] + w[1] * chunks[1][0]) / w[:2].sum(), atol=1e-6)
    want = (w[0] * chunks[0][2] + w[1] * chunks[1][1] + w[2] * chunks[2][0]) / w.sum()
    np.testing.assert_allclose(got[2], want, atol=1e-6)
    np.testing.assert_allclose(policy.act(obs[1], [7], [0])[0], chunks[1][0], atol=1e-6)  # a new episode


def test_an_ensemble_window_averages_only_the_newest_chunks():
    torch.manual_seed(0)
    model = build_model({**TINY_ACT, "ensemble_m": 0.5, "ensemble_window": 2}).eval()
    policy = make_policy(model, InputScaling(), input_keys("no_vision"), bf16=False)
    obs = [_obs(1, seed=t) for t in range(3)]
    with torch.no_grad():
        chunks = [model.sample(InputScaling()(o, input_keys("no_vision")))[0].numpy() for o in obs]
    got = [policy.act(o, [7], [t])[0] for t, o in enumerate(obs)]
    w = np.exp(-0.5 * np.arange(2))  # the oldest of the window weighs most
    np.testing.assert_allclose(got[2], (w[0] * chunks[1][1] + w[1] * chunks[2][0]) / w.sum(), atol=1e-6)
    wide = with_execution(policy, ensemble_window=3)
    assert wide.ensemble_window == 3 and policy.ensemble_window == 2
    with pytest.raises(ValueError, match="ensemble_window"):
        model_config({**TINY_ACT, "ensemble_window": 0})


def test_a_chunk_as_the_mean_of_several_samples_starts_from_the_single_samples_noise():
    policy = _policy()
    obs = _obs(2)
    single = policy._sample(obs, [0, 1], [4, 5], [0, 0])
    mean = with_execution(policy, samples=3)
    assert mean.noise(4, 0, 0).equal(policy.noise(4, 0)) and not mean.noise(4, 0, 1).equal(policy.noise(4, 0))
    draws = [with_execution(policy)._sample(obs, [0, 1], [4, 5], [0, 0])]
    for j in (1, 2):
        one = with_execution(policy)
        one.noise = lambda e, t, _s=0, j=j: policy.noise(e, t, j)
        draws.append(one._sample(obs, [0, 1], [4, 5], [0, 0]))
    np.testing.assert_allclose(draws[0], single, rtol=0, atol=0)
    np.testing.assert_allclose(mean._sample(obs, [0, 1], [4, 5], [0, 0]), np.mean(draws, axis=0), atol=1e-6)


def test_other_execution_settings_share_the_weights_and_leave_the_trained_policy_as_it_was():
    policy = _policy()  # horizon 8, action_steps 3
    obs = _obs(2)
    trained = [policy.act(obs, [0, 1], [t, t]) for t in range(8)]
    every = with_execution(policy, action_steps=1)
    assert every.model is policy.model and policy.action_steps == 3 and every.action_steps == 1
    sampled = []
    real = every.model.sample
    every.model.sample = lambda o, noise: sampled.append(len(noise)) or real(o, noise)
    steps = [every.act(obs, [0, 1], [t, t]) for t in range(8)]
    del every.model.sample
    assert sampled == [2] * 8  # a chunk every step: each step executes its chunk's first action
    np.testing.assert_allclose(steps[0], trained[0], atol=1e-6)  # step 0: the same chunk (noise of episode, step)
    assert not np.allclose(np.stack(steps[1:3]), np.stack(trained[1:3]))
    again = [with_execution(policy).act(obs, [0, 1], [t, t]) for t in range(1)]
    np.testing.assert_array_equal(again[0], trained[0])
    with pytest.raises(ValueError, match="action_steps"):
        with_execution(policy, action_steps=9)
    with pytest.raises(ValueError, match="ensembl"):
        with_execution(policy, temporal_ensemble=True)  # diffusion has no ensembling
    with pytest.raises(TypeError, match="no chunks"):
        with_execution(make_policy(torch.nn.Identity(), InputScaling(), (), False))
    torch.manual_seed(0)
    act = make_policy(build_model({**TINY_ACT, "action_steps": 2}).eval(), InputScaling(), input_keys("no_vision"),
                      bf16=False)  # fmt: skip
    queued = with_execution(act, temporal_ensemble=False)
    assert act.ensemble and not queued.ensemble and queued.action_steps == 2


def test_another_ddim_spacing_samples_on_the_same_weights_and_leaves_the_trained_policy_as_it_was():
    policy = _policy()  # leading spacing
    obs = _obs(2)
    trailing = with_execution(policy, timestep_spacing="trailing")
    assert trailing.model is not policy.model and trailing.model.unet is policy.model.unet
    assert trailing.model.sampler.timesteps[0] == 99 and policy.model.sampler.timesteps[0] < 99
    assert policy.model.cfg.timestep_spacing == "leading" and trailing.model.cfg.timestep_spacing == "trailing"
    want = with_execution(policy).act(obs, [0, 1], [0, 0])
    rebuilt = make_policy(build_model({**TINY, "timestep_spacing": "trailing"}), policy.scaling, policy.keys, False)
    rebuilt.model.load_state_dict(policy.model.state_dict())
    got = trailing.act(obs, [0, 1], [0, 0])
    np.testing.assert_allclose(got, rebuilt.act(obs, [0, 1], [0, 0]), atol=1e-6)  # as a model built trailing
    assert not np.allclose(got, want)
    np.testing.assert_array_equal(with_execution(policy).act(obs, [0, 1], [0, 0]), want)
    with pytest.raises(ValueError, match="timestep_spacing"):
        with_execution(policy, timestep_spacing="uniform")
    act = make_policy(build_model(TINY_ACT).eval(), InputScaling(), input_keys("no_vision"), bf16=False)
    with pytest.raises(ValueError, match="no DDIM"):
        with_execution(act, timestep_spacing="trailing")


def test_act_l1_fits_the_median_of_sparse_commands_and_l2_their_mean():
    # labels as a keyboard's: one axis pressed (+1) on 20 % of the steps, 0 otherwise, whatever the state
    obs = InputScaling()(_obs(64), input_keys("no_vision"))
    pressed = torch.from_numpy(np.random.default_rng(0).random((64, 6, 1)) < 0.2).float()
    actions = torch.cat([pressed, torch.zeros(64, 6, 2)], -1)
    moves = {}
    for loss in ("l1", "l2"):
        torch.manual_seed(0)
        model = build_model({**TINY_ACT, "cvae": False, "dropout": 0.0, "loss": loss})
        opt = torch.optim.Adam(model.parameters(), lr=3e-3)
        for _ in range(150):
            opt.zero_grad()
            model.training_loss(obs, actions).backward()
            opt.step()
        with torch.no_grad():
            moves[loss] = model.eval().sample(obs)[..., 0].mean().item()
    assert abs(moves["l1"]) < 0.05  # the median: no motion
    assert abs(moves["l2"] - pressed.mean().item()) < 0.05  # the mean: the pressed fraction
    with pytest.raises(ValueError, match="loss"):
        model_config({**TINY_ACT, "loss": "huber"})
