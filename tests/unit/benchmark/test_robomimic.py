"""robomimic's BC trained by robomimic's own code on one of our datasets, then acting through its
RolloutPolicy in the benchmark protocol (real robomimic 0.3.0, real torchvision modules)."""

import json

import h5py
import numpy as np
import pytest
import torch

from auginsert import benchmark
from auginsert.benchmark import robomimic
from auginsert.models import InputScaling


@pytest.fixture(scope="module")
def dataset(tiny_dataset):
    return tiny_dataset


@pytest.fixture(scope="module")
def trained(dataset, tmp_path_factory):
    out = tmp_path_factory.mktemp("robomimic_bc") / "policy"
    record = out / "trained.json"
    kwargs = {"steps": 30, "batch_size": 16, "seed": 0, "threads": 1, "steps_per_epoch": 10}
    checkpoint = benchmark.train_policy("auginsert.benchmark.robomimic:train", dataset, out, record, kwargs)
    return checkpoint, record


def test_robomimic_trains_on_the_train_mask_scaled_as_our_trainer_scales_it(dataset, trained):
    checkpoint, record = trained
    assert checkpoint == record.parent / "model.pth" and checkpoint.exists()
    entry = json.loads(record.read_text())
    assert entry["checkpoint"] == str(checkpoint) and entry["trainer"] == "auginsert.benchmark.robomimic:train"
    state = torch.load(checkpoint, map_location="cpu", weights_only=False)
    assert state["algo_name"] == "bc" and "model" in state  # robomimic's own checkpoint format
    assert sorted(state["shape_metadata"]["all_obs_keys"]) == ["ft_history", "proprio"]
    with h5py.File(dataset, "r") as src, h5py.File(record.parent / "inputs.hdf5", "r") as inputs:
        names = sorted(n.decode() for n in src["mask/train"][()])
        assert sorted(n.decode() for n in inputs["mask/train"][()]) == names
        raw = {k: np.concatenate([src["data"][n]["obs"][k][()] for n in names]) for k in robomimic.KEYS}
        scaling = InputScaling().fitted(raw, "quantity")
        first = names[0]
        expected = scaling({k: src["data"][first]["obs"][k][()] for k in robomimic.KEYS}, robomimic.KEYS)
        for key in robomimic.KEYS:
            np.testing.assert_allclose(inputs["data"][first]["obs"][key][()], expected[key].numpy())
        np.testing.assert_array_equal(inputs["data"][first]["actions"][()], src["data"][first]["actions"][()])
    saved = InputScaling.from_dict(json.loads((record.parent / "scaling.json").read_text()))
    assert saved.as_dict() == scaling.as_dict()


def test_the_rollout_policy_acts_in_range_through_robomimics_api(dataset, trained):
    checkpoint, _ = trained
    policy = benchmark.build("auginsert.benchmark.robomimic:rollout_policy", {"checkpoint": str(checkpoint)})
    assert policy.modalities == "no_vision"
    with h5py.File(dataset, "r") as src:
        name = sorted(src["data"])[0]
        obs = {k: src["data"][name]["obs"][k][:4] for k in robomimic.KEYS}
    for episode in range(4):
        policy.reset(episode)
    actions = policy.act(obs, [0, 1, 2, 3])
    assert actions.shape == (4, 3) and np.all(np.abs(actions) <= 1)
    one = policy.act({k: v[1:2] for k, v in obs.items()}, [1])  # each row on its own: the same action
    np.testing.assert_allclose(one[0], actions[1], rtol=0, atol=1e-6)
    checked = benchmark.ProtocolPolicy(policy, "robomimic_bc", ("ft_history", "proprio"))
    assert checked.act(obs, [0, 1, 2, 3], [0, 0, 0, 0]).shape == (4, 3)


def test_a_trainer_that_fails_is_named_and_leaves_no_record(dataset, tmp_path):
    record = tmp_path / "policy/trained.json"
    with pytest.raises(benchmark.PolicyError, match=r"trainer 'auginsert.benchmark.robomimic:train' raised TypeError"):
        benchmark.train_policy("auginsert.benchmark.robomimic:train", dataset, tmp_path / "policy", record,
                               {"steps": 2, "batch_size": 4, "seed": 0, "epochs": 3})  # fmt: skip
    assert not record.exists()
    with pytest.raises(benchmark.PolicyError, match="no_such_module"):
        benchmark.train_policy("no_such_module:train", dataset, tmp_path / "p", record, {})


def test_a_checkpoint_without_its_scaling_is_refused_by_name(trained, tmp_path):
    lone = tmp_path / "model.pth"
    lone.write_bytes(trained[0].read_bytes())
    with pytest.raises(benchmark.PolicyError, match="scaling.json"):
        benchmark.build("auginsert.benchmark.robomimic:rollout_policy", {"checkpoint": str(lone)})
