"""Dataset-statistics normalisation of F/T and proprio: fitted on training samples, saved, checked."""

import json

import numpy as np
import pytest
import torch

from auginsert.models import InputScaling
from auginsert.models.scaling import STD_FLOOR


def _samples(rng, n=500):
    ft = np.zeros((n, 32, 12), np.float32)
    ft[..., 2] = rng.normal(20.0, 10.0, (n, 32))  # insertion force, N
    ft[..., 0] = rng.normal(0.0, 0.2, (n, 32))  # lateral force: +-0.002 after unit scaling
    prop = np.tile(np.array([0, -0.06, 0.625, 0.5, -0.5, -0.5, -0.5, 0, 0.06, 0.625, 0.5, -0.5, 0.5, 0.5]), (n, 1))
    prop[:, 0] += rng.normal(0.0, 0.012, n)  # x offsets of ~1 cm; the quaternions stay constant
    return {"ft_history": ft, "proprio": prop.astype(np.float32)}


def test_fitted_inputs_are_standardised_per_channel_and_constant_channels_keep_a_floor():
    samples = _samples(np.random.default_rng(0))
    scaling = InputScaling().fitted(samples)
    out = scaling(samples, ("ft_history", "proprio"))
    ft, prop = out["ft_history"].reshape(-1, 12), out["proprio"]
    for channel in (0, 2):  # the varying F/T channels: mean 0, std 1 (lateral force was 1/500 of a unit)
        assert float(ft[:, channel].mean()) == pytest.approx(0.0, abs=1e-3)
        assert float(ft[:, channel].std()) == pytest.approx(1.0, rel=1e-2)
    assert float(prop[:, 0].std()) == pytest.approx(1.0, rel=1e-2)
    assert scaling.stats["proprio"]["std"][3] == STD_FLOOR["proprio"][3]  # a constant quaternion component
    assert float(prop[:, 3].abs().max()) < 1e-4  # stays ~0, not amplified noise
    assert scaling.stats["ft_history"]["std"][5] == STD_FLOOR["ft_history"][5]


def test_values_far_outside_the_training_distribution_are_clipped_not_normalised_away():
    scaling = InputScaling().fitted(_samples(np.random.default_rng(1)))
    noisy = _samples(np.random.default_rng(2), 4)
    noisy["ft_history"][..., 0] += 5.0  # the sensor-noise condition's 5 N: 25 training stds
    out = scaling(noisy, ("ft_history",))["ft_history"]
    assert float(out[..., 0].min()) == scaling.norm_clip


def test_stats_round_trip_through_a_checkpoint_and_give_the_same_inputs():
    samples = _samples(np.random.default_rng(3), 50)
    scaling = InputScaling().fitted(samples)
    restored = InputScaling.from_dict(json.loads(json.dumps(scaling.as_dict())))
    assert restored == scaling
    a, b = scaling(samples, ("ft_history", "proprio")), restored(samples, ("ft_history", "proprio"))
    assert all(torch.equal(a[k], b[k]) for k in a)


def test_broken_or_missing_stats_are_refused_by_name():
    good = InputScaling().fitted(_samples(np.random.default_rng(4), 20)).as_dict()
    nan = json.loads(json.dumps(good))
    nan["stats"]["proprio"]["std"][0] = float("nan")
    with pytest.raises(ValueError, match="stats of 'proprio' are not finite"):
        InputScaling.from_dict(nan)
    short = json.loads(json.dumps(good))
    short["stats"]["ft_history"]["mean"] = short["stats"]["ft_history"]["mean"][:6]
    with pytest.raises(ValueError, match="need 12 channels"):
        InputScaling.from_dict(short)
    with pytest.raises(ValueError, match="lacks 'normalize' or 'stats'"):
        InputScaling.from_dict({k: v for k, v in good.items() if k != "stats"})
    no_ft = {**good, "stats": {"proprio": good["stats"]["proprio"]}}
    with pytest.raises(ValueError, match=r"no statistics for \['ft_history'\]"):
        InputScaling.from_dict(no_ft).require(("ft_history", "proprio"))
    InputScaling.from_dict(no_ft).require(("left_wrist_rgb", "proprio"))  # a no_touch model needs no F/T stats


def test_one_std_per_quantity_keeps_the_f_t_channels_relative_size():
    samples = _samples(np.random.default_rng(3))
    per_channel = InputScaling().fitted(samples)
    per_quantity = InputScaling().fitted(samples, ft_std="quantity")
    std = np.array(per_quantity.stats["ft_history"]["std"])
    forces, torques = [0, 1, 2, 6, 7, 8], [3, 4, 5, 9, 10, 11]
    assert np.allclose(std[forces], std[0]) and np.allclose(std[torques], std[3])
    channel = np.array(per_channel.stats["ft_history"]["std"])
    assert std[0] == pytest.approx(
        np.sqrt(np.mean(np.array(samples["ft_history"]).reshape(-1, 12)[:, forces].std(0) ** 2)) / 100, rel=1e-3
    )
    assert std[0] > 10 * channel[0]  # the lateral force is no longer magnified to unit std
    assert per_quantity.stats["ft_history"]["mean"] == per_channel.stats["ft_history"]["mean"]
    assert per_quantity.stats["proprio"] == per_channel.stats["proprio"]
    with pytest.raises(ValueError, match="ft_std must be 'channel' or 'quantity'"):
        InputScaling().fitted(samples, ft_std="arm")
