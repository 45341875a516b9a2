"""The train stage on a tiny model: sampling of k copies, determinism, selection and resume."""

import json
import logging
import pathlib
import subprocess
import sys

import h5py
import numpy as np
import pytest
import torch
import yaml

from auginsert.config import TrainConfig
from auginsert.dataset import DemoFileError
from auginsert.modalities import input_keys
from auginsert.models import InputScaling, load_checkpoint, load_policy
from auginsert.models.policy import seal
from auginsert.models.scaling import AUTHORS
from auginsert.train import loop, resume
from auginsert.train.data import ReplayData
from auginsert.utils import device as devices
from auginsert.variations.catalog import load_catalog

ROOT = pathlib.Path(__file__).resolve().parents[3]
CATALOG = load_catalog(yaml.safe_load((ROOT / "config/config.yaml").read_text())["variations"])
TINY = {"type": "perceiver_bc", "dim": 32, "heads": 4, "latents": 4, "latent_depth": 2,
        "head_hidden": [16, 8, 32, 16], "actor_hidden": [32, 32]}  # fmt: skip
ENTRIES = [e for f in CATALOG.train_sets["noise"] for e in CATALOG.factors[f].entries("train")]
CPU = torch.device("cpu")
CUDA = pytest.mark.skipif(not torch.cuda.is_available(), reason="CUDA is not available")
# A fresh interpreter in which the simulator and the workflow's other dependencies cannot be imported
# (as on a bare GPU node): the modules below are found but fail to load.
BLOCKED = ("robosuite", "mujoco", "mink", "shapely", "OpenGL", "tqdm", "yaml", "snakemake", "pandas", "matplotlib")
WITHOUT_SIMULATOR = f"""
import importlib.abc, importlib.machinery, runpy, sys
class Refuse(importlib.abc.Loader):
    def create_module(self, spec):
        raise ImportError("not installed here: " + spec.name)
    def exec_module(self, module):
        pass
class Block(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path, target=None):
        if name.split(".")[0] in {BLOCKED!r}:
            return importlib.machinery.ModuleSpec(name, Refuse())
sys.meta_path.insert(0, Block())
sys.argv = sys.argv[1:]
runpy.run_path(sys.argv[0], run_name="__main__")
"""


@pytest.fixture(scope="module")
def dataset(tiny_dataset):
    return tiny_dataset


def _cfg(**over):
    base = {"modalities": "no_vision", "k": 1, "seed": 0, "steps": 6, "batch_size": 8, "lr": 1e-3, "eval_every": 2,
            "rollout_episodes": 2, "rollout_seed": 5, "rollout_envs": 2, "rollout_workers": 0, "model": TINY,
            "precision": "fp32", "threads": 1}  # fmt: skip
    return TrainConfig.from_dict({**base, **over})


def test_sampler_draws_the_first_k_copies(dataset):
    data = ReplayData(dataset, "train", 1, ("proprio",))
    assert len(data.demos) == 2 and all(len(copies) == 2 for copies in data.demos)
    with pytest.raises(ValueError, match="has 2 augmented copies, k = 3 requested"):
        ReplayData(dataset, "train", 3, ("proprio",))
    obs, actions, is_pad = data.batch(np.random.default_rng(0), 16)
    assert obs["proprio"].shape == (16, 14) and actions.shape == (16, 3) and set(obs) == {"proprio"}
    assert is_pad.shape == (16, 1) and not is_pad.any()


def test_ordered_batches_read_the_copy_asked_for_and_refuse_one_not_loaded(dataset):
    data = ReplayData(dataset, "valid", 1, ("proprio",))
    (obs0, act0, _), (obs1, act1, _) = (next(data.ordered(10**6, j)) for j in (0, 1))
    steps = [min(t, len(data.demos[d][1].actions) - 1) for d, t in data.index]
    assert np.array_equal(act0, np.stack([data.demos[d][0].actions[t] for d, t in data.index]).astype(np.float32))
    expected = np.stack([data.demos[d][1].obs["proprio"][t] for (d, _), t in zip(data.index, steps, strict=True)])
    assert np.array_equal(obs1["proprio"], expected.astype(obs1["proprio"].dtype))
    assert not np.array_equal(obs0["proprio"], obs1["proprio"])  # an augmented copy, not the canonical one
    with pytest.raises(ValueError, match=r"copy 2 not loaded: copies 0..1"):
        next(data.ordered(8, 2))


def test_validation_loss_on_augmented_copies_uses_the_runs_model_and_shapes(dataset):
    trainer = loop.Trainer(_cfg(rollout_episodes=0), dataset, ENTRIES)
    varied = trainer.replays("valid", 1)
    assert trainer.validation_loss(varied, 0) == trainer.validation_loss()
    assert trainer.validation_loss(varied, 1) != trainer.validation_loss()


def _weights(path):
    return torch.load(path, weights_only=False)["model"]


def test_same_seed_same_weights_and_resume_after_a_kill(dataset, tmp_path, monkeypatch):
    first = loop.run(_cfg(), dataset, ENTRIES, tmp_path / "a")
    loop.run(_cfg(), dataset, ENTRIES, tmp_path / "b")
    for name, value in _weights(tmp_path / "a/checkpoint.pt").items():
        torch.testing.assert_close(_weights(tmp_path / "b/checkpoint.pt")[name], value, rtol=0, atol=0)

    real_step = loop.Trainer.train_step

    def dying_step(self):
        if self.step == 4:
            raise KeyboardInterrupt("killed")  # after the step-4 resume checkpoint, mid-round
        return real_step(self)

    monkeypatch.setattr(loop.Trainer, "train_step", dying_step)
    with pytest.raises(KeyboardInterrupt):
        loop.run(_cfg(), dataset, ENTRIES, tmp_path / "c")
    assert (tmp_path / "c/resume.pt").exists() and not (tmp_path / "c/checkpoint.pt").exists()
    monkeypatch.setattr(loop.Trainer, "train_step", real_step)
    resumed = loop.run(_cfg(), dataset, ENTRIES, tmp_path / "c")
    assert resumed == first
    for name, value in _weights(tmp_path / "a/checkpoint.pt").items():
        torch.testing.assert_close(_weights(tmp_path / "c/checkpoint.pt")[name], value, rtol=0, atol=0)
    assert (tmp_path / "a/metrics.jsonl").read_text() == (tmp_path / "c/metrics.jsonl").read_text()
    assert not (tmp_path / "a/resume.pt").exists() and not (tmp_path / "c/resume.pt").exists()


def _scripted_rounds(monkeypatch, rates):
    """Selection rounds with the given success rates in order (the selection rule under test, not
    the simulator: a tiny model trained for a few steps never succeeds)."""
    rounds = iter(rates)

    def rollout_success(self):
        rate = next(rounds)
        return rate, [{"success": i < 10 * rate, "failure": None if i < 10 * rate else "horizon"} for i in range(10)]

    monkeypatch.setattr(loop.Trainer, "rollout_success", rollout_success)


def test_a_perfect_round_stops_the_run_with_the_weights_the_full_run_selects(dataset, tmp_path, monkeypatch, caplog):
    rates = [0.5, 1.0, 0.5, 1.0, 0.8]
    _scripted_rounds(monkeypatch, rates)
    full = loop.run(_cfg(steps=10), dataset, ENTRIES, tmp_path / "full")
    _scripted_rounds(monkeypatch, rates)
    with caplog.at_level(logging.INFO, logger="auginsert.train.loop"):
        stopped = loop.run(_cfg(steps=10, stop_when_perfect=True), dataset, ENTRIES, tmp_path / "stopped")
    assert full == stopped == {"step": 4, "success": 1.0}
    for name, value in _weights(tmp_path / "full/checkpoint.pt").items():
        torch.testing.assert_close(_weights(tmp_path / "stopped/checkpoint.pt")[name], value, rtol=0, atol=0)
    full_rows = (tmp_path / "full/metrics.jsonl").read_text().splitlines()
    stopped_rows = (tmp_path / "stopped/metrics.jsonl").read_text().splitlines()
    assert len(full_rows) == 5 and stopped_rows == full_rows[:2]  # the same rounds, up to the perfect one
    assert "stopped at step 4 of 10: the round of step 4 succeeded in every rollout" in caplog.text
    assert "round at step 4 took" in caplog.text and not (tmp_path / "stopped/resume.pt").exists()


def test_a_run_resumed_after_its_perfect_round_ends_at_once(dataset, tmp_path, monkeypatch):
    cfg = _cfg(steps=10, stop_when_perfect=True)
    _scripted_rounds(monkeypatch, [1.0])
    real_save = loop._save

    def dying_save(obj, path):  # killed just after the step-2 resume checkpoint, before the stop
        real_save(obj, path)
        if path.name == "resume.pt":
            raise KeyboardInterrupt("killed")

    monkeypatch.setattr(loop, "_save", dying_save)
    with pytest.raises(KeyboardInterrupt):
        loop.run(cfg, dataset, ENTRIES, tmp_path)
    monkeypatch.setattr(loop, "_save", real_save)
    _scripted_rounds(monkeypatch, [])  # a round now would raise StopIteration
    assert loop.run(cfg, dataset, ENTRIES, tmp_path) == {"step": 2, "success": 1.0}


def _kill_at_step_4(monkeypatch, cfg, dataset, out):
    real_step = loop.Trainer.train_step

    def dying_step(self):
        if self.step == 4:
            raise KeyboardInterrupt("killed")
        return real_step(self)

    monkeypatch.setattr(loop.Trainer, "train_step", dying_step)
    with pytest.raises(KeyboardInterrupt):
        loop.run(cfg, dataset, ENTRIES, out)
    monkeypatch.setattr(loop.Trainer, "train_step", real_step)
    assert (out / "resume.pt").exists()


def test_a_resume_checkpoint_of_another_run_is_discarded_with_the_reason(dataset, tmp_path, monkeypatch, caplog):
    loop.run(_cfg(lr=3e-4), dataset, ENTRIES, tmp_path / "fresh")
    _kill_at_step_4(monkeypatch, _cfg(lr=1e-3), dataset, tmp_path / "stale")
    with caplog.at_level("WARNING"):
        loop.run(_cfg(lr=3e-4), dataset, ENTRIES, tmp_path / "stale")
    assert "resume.pt discarded" in caplog.text and "train.lr 0.001 -> 0.0003" in caplog.text
    for name, value in _weights(tmp_path / "fresh/checkpoint.pt").items():
        torch.testing.assert_close(_weights(tmp_path / "stale/checkpoint.pt")[name], value, rtol=0, atol=0)
    assert (tmp_path / "fresh/metrics.jsonl").read_text() == (tmp_path / "stale/metrics.jsonl").read_text()


def test_a_resume_fingerprint_names_a_changed_dataset_steps_entries_or_device(dataset, tmp_path):
    def fingerprint(cfg, path=dataset, entries=ENTRIES, device=CPU):
        return resume.fingerprint(cfg, path, entries, device)

    base = fingerprint(_cfg())
    other = tmp_path / "dataset.hdf5"
    other.write_bytes(dataset.read_bytes()[:-1] + b"x")  # one byte of content differs
    assert resume.differences(base, fingerprint(_cfg())) == []
    assert [d.split(" (")[0] for d in resume.differences(base, fingerprint(_cfg(), other))] == [
        "dataset content differs"
    ]
    assert resume.differences(base, fingerprint(_cfg(steps=8))) == ["train.steps 6 -> 8"]
    assert resume.differences(base, fingerprint(_cfg(), entries=[])) == ["training variation entries differ"]
    # train.device: auto resolves per machine; a resume on another device type starts afresh
    assert resume.differences(base, fingerprint(_cfg(), device=torch.device("cuda", 0))) == ["device cpu -> cuda"]


def test_a_truncated_resume_checkpoint_is_named_and_discarded(dataset, tmp_path, monkeypatch, caplog):
    _kill_at_step_4(monkeypatch, _cfg(), dataset, tmp_path)
    data = (tmp_path / "resume.pt").read_bytes()
    (tmp_path / "resume.pt").write_bytes(data[: len(data) // 2])
    with caplog.at_level("WARNING"):
        loop.run(_cfg(steps=2), dataset, ENTRIES, tmp_path)
    assert f"{tmp_path / 'resume.pt'} discarded" in caplog.text and "cannot be read" in caplog.text
    assert torch.load(tmp_path / "checkpoint.pt", weights_only=False)["metrics"][0]["step"] == 2


def test_checkpoint_is_an_explicit_dict(dataset, tmp_path):
    selected = loop.run(_cfg(steps=4), dataset, ENTRIES, tmp_path)
    ckpt = torch.load(tmp_path / "checkpoint.pt", weights_only=False)
    assert set(ckpt) >= {"model", "config", "scaling", "model_config", "provenance", "metrics", "selected", "rng"}
    assert ckpt["scaling"]["torque_nm"] == 6.0 and ckpt["provenance"]["seed"] == 0
    assert ckpt["selected"] == selected and ckpt["selected"]["step"] in (2, 4)
    rows = [json.loads(line) for line in (tmp_path / "metrics.jsonl").read_text().splitlines() if line]
    assert len(rows) == 2 and all({"loss", "valid_loss", "rollout_success", "curve"} <= set(r) for r in rows)
    assert [p["step"] for r in rows for p in r["curve"]] == [1, 2, 3, 4]  # eval_every 2: a point every step
    assert rows[1]["valid_loss"] == rows[1]["curve"][-1]["valid_loss"]


def test_normalisation_statistics_come_from_the_training_split_and_travel_with_the_checkpoint(dataset, tmp_path):
    loop.run(_cfg(steps=2), dataset, ENTRIES, tmp_path)
    ckpt = torch.load(tmp_path / "checkpoint.pt", weights_only=False)
    assert ckpt["scaling"]["normalize"] and set(ckpt["scaling"]["stats"]) == {"ft_history", "proprio"}
    train = ReplayData(dataset, "train", 1, ("proprio",))  # k = 1: canonical + first copy of train demos
    expected = InputScaling().fitted({"proprio": train.samples("proprio")}).stats["proprio"]
    assert ckpt["scaling"]["stats"]["proprio"] == {k: list(v) for k, v in expected.items()}
    policy, _ = load_policy(tmp_path / "checkpoint.pt", precision="fp32")
    obs, _, _ = train.batch(np.random.default_rng(0), 4)
    assert policy.scaling.stats["proprio"] == expected
    assert np.abs(policy.scaling(obs, ("proprio",))["proprio"].numpy().mean(0)).max() < 5.0

    ckpt["scaling"]["stats"]["proprio"]["std"][0] = float("inf")
    torch.save(seal(ckpt), tmp_path / "broken.pt")
    with pytest.raises(ValueError, match=r"broken\.pt: input scaling is not usable.*not finite"):
        load_policy(tmp_path / "broken.pt")


def test_the_authors_input_scaling_trains_and_travels_with_the_checkpoint(dataset, tmp_path):
    cfg = _cfg(modalities="no_vision", steps=2, rollout_episodes=0, normalize=False, input_scaling="authors")
    loop.run(cfg, dataset, ENTRIES, tmp_path)
    policy, state = load_policy(tmp_path / "checkpoint.pt", "fp32")
    assert policy.scaling == AUTHORS and not policy.scaling.normalize
    obs, _, _ = next(ReplayData(dataset, "valid", 0, ("ft_history", "proprio")).ordered(8))
    scaled = policy.scaling(obs, ("ft_history", "proprio"))
    force = obs["ft_history"][..., :3] / 100.0
    torque = obs["ft_history"][..., 3:6] / 2.0
    np.testing.assert_allclose(scaled["ft_history"][..., :3].numpy(), np.clip(force, -1, 1), rtol=1e-6)
    np.testing.assert_allclose(scaled["ft_history"][..., 3:6].numpy(), np.clip(torque, -1, 1), rtol=1e-6)
    np.testing.assert_array_equal(scaled["proprio"].numpy(), obs["proprio"].astype(np.float32))  # raw world frame


def test_normalisation_can_be_switched_off(dataset, tmp_path):
    loop.run(_cfg(steps=2, normalize=False), dataset, ENTRIES, tmp_path)
    scaling = torch.load(tmp_path / "checkpoint.pt", weights_only=False)["scaling"]
    assert scaling["normalize"] is False and scaling["stats"] == {}


def test_a_checkpoint_whose_content_changed_is_refused(dataset, tmp_path, caplog):
    loop.run(_cfg(steps=2), dataset, ENTRIES, tmp_path)
    load_checkpoint(tmp_path / "checkpoint.pt")
    ckpt = torch.load(tmp_path / "checkpoint.pt", weights_only=False)
    name = next(iter(ckpt["model"]))
    ckpt["model"][name].view(-1)[0] += 1.0  # one weight differs, the file is a valid torch file
    torch.save(ckpt, tmp_path / "edited.pt")
    with pytest.raises(ValueError, match=r"edited\.pt is corrupted: its content does not match its digest"):
        load_checkpoint(tmp_path / "edited.pt")
    raw = bytearray((tmp_path / "checkpoint.pt").read_bytes())
    for i in range(64):  # 64 flipped bytes in the middle of the file (the tensor data)
        raw[len(raw) // 2 + i] ^= 0xFF
    (tmp_path / "flipped.pt").write_bytes(bytes(raw))
    with pytest.raises(ValueError, match=r"flipped\.pt (is corrupted|cannot be read)"):
        load_checkpoint(tmp_path / "flipped.pt")
    older = torch.load(tmp_path / "checkpoint.pt", weights_only=False)
    del older["digest"]  # written before digests existed: loads, with a warning
    torch.save(older, tmp_path / "unsealed.pt")
    with caplog.at_level(logging.WARNING, logger="auginsert.models.policy"):
        load_checkpoint(tmp_path / "unsealed.pt")
    assert "carries no content digest" in caplog.text


def _edited_copy(dataset, path, edit):
    path.write_bytes(dataset.read_bytes())
    with h5py.File(path, "r+") as f:
        edit(f)
    return path


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (lambda f: f["data"].__delitem__("demo_1"), "mask/train names data/demo_1, which the file lacks"),
        (lambda f: f["data/demo_0/obs"].__delitem__("proprio"), "data/demo_0 lacks obs/proprio"),
        (lambda f: f["data/demo_0/actions"].__setitem__((3, 1), np.nan), "data/demo_0/actions holds NaN or inf"),
        (lambda f: f["data/demo_0/obs/proprio"].__setitem__((0, 0), np.inf), "data/demo_0/obs/proprio holds NaN"),
    ],
)
def test_a_broken_dataset_is_named_with_what_is_wrong_and_the_rule_to_rerun(dataset, tmp_path, edit, message):
    broken = _edited_copy(dataset, tmp_path / "dataset.hdf5", edit)
    with pytest.raises(DemoFileError, match="augment_merge") as err:
        ReplayData(broken, "train", 1, ("proprio",))
    assert str(err.value).startswith(f"{broken}: ") and message in str(err.value) and "\n" not in str(err.value)


def test_a_truncated_dataset_is_named(dataset, tmp_path):
    truncated = tmp_path / "dataset.hdf5"
    truncated.write_bytes(dataset.read_bytes()[: dataset.stat().st_size // 2])
    with pytest.raises(DemoFileError, match=r"dataset\.hdf5: unreadable or truncated HDF5 .*augment_merge"):
        ReplayData(truncated, "train", 1, ("proprio",))


def _all_tensors(value):
    if isinstance(value, torch.Tensor):
        yield value
    elif isinstance(value, dict):
        for item in value.values():
            yield from _all_tensors(item)
    elif isinstance(value, list | tuple):
        for item in value:
            yield from _all_tensors(item)


def test_without_rollouts_the_last_round_is_kept_and_the_checkpoint_round_trips(dataset, tmp_path, caplog):
    cfg = _cfg(modalities="full", steps=4, rollout_episodes=0, device="cpu")
    with caplog.at_level(logging.INFO, logger="auginsert.train.loop"):
        selected = loop.run(cfg, dataset, ENTRIES, tmp_path)
    assert selected == {"step": 4, "success": None} and "device cpu (" in caplog.text and "rollouts:" not in caplog.text
    ckpt = torch.load(tmp_path / "checkpoint.pt", weights_only=False)
    assert ckpt["provenance"]["device"] == "cpu" and {t.device.type for t in _all_tensors(ckpt)} == {"cpu"}
    assert [r["rollout_success"] for r in (json.loads(x) for x in (tmp_path / "metrics.jsonl").open())] == [None, None]

    trainer = loop.Trainer(cfg, dataset, ENTRIES)  # the same run in memory: same seed, same weights
    while trainer.step < cfg.steps:
        trainer.train_step()
    policy, _ = load_policy(tmp_path / "checkpoint.pt", precision="fp32", device="cpu")
    obs, _, _ = next(ReplayData(dataset, "valid", 0, policy.keys).ordered(16))
    torch.testing.assert_close(policy(obs), trainer.policy(obs), rtol=0, atol=0)


def test_training_imports_no_simulator_and_its_checkpoint_evaluates_on_the_cpu(dataset, tmp_path):
    """benchmarks/gpu_check.py on the CPU, where the simulator, tqdm and PyYAML cannot be imported;
    then its verify step, with a rollout, where they can."""
    script, out = ROOT / "benchmarks/gpu_check.py", tmp_path / "check"
    model = json.dumps({k: v for k, v in TINY.items() if k != "type"})
    args = ["train", str(dataset), str(out), "--device", "cpu", "--steps", "4", "--bench-steps", "2", "--batch", "8",
            "--k", "1", "--threads", "1", "--model", model]  # fmt: skip
    proc = subprocess.run([sys.executable, "-c", WITHOUT_SIMULATOR, str(script), *args],
                          capture_output=True, text=True, timeout=300, cwd=ROOT)  # fmt: skip
    assert proc.returncode == 0, proc.stderr[-3000:]
    report = json.loads((out / "gpu_check.json").read_text())
    assert report["device"] == "cpu" and report["throughput"]["samples_per_s"] > 0
    assert 0 <= report["throughput"]["data_wait_fraction"] < 1 and len(report["training"]["curve"]) == 4

    verify = subprocess.run([sys.executable, str(script), "verify", str(out), str(dataset), "--episodes", "1"],
                            capture_output=True, text=True, timeout=300, cwd=ROOT)  # fmt: skip
    assert verify.returncode == 0, verify.stderr[-3000:]
    result = json.loads((out / "verify.json").read_text())
    assert result["max_abs_action_diff"] == {"fp32": 0.0, "run": 0.0} and result["cpu_rollouts"]["episodes"] == 1


@CUDA
def test_a_checkpoint_trained_on_the_gpu_loads_and_acts_on_the_cpu(dataset, tmp_path, monkeypatch):
    cfg = _cfg(modalities="full", steps=4, rollout_episodes=0, device="cuda", precision="fp32")
    loop.run(cfg, dataset, ENTRIES, tmp_path / "a")
    loop.run(cfg, dataset, ENTRIES, tmp_path / "b")
    a, b = (torch.load(tmp_path / f"{x}/checkpoint.pt", weights_only=False) for x in "ab")
    assert {t.device.type for t in _all_tensors(a)} == {"cpu"} and a["provenance"]["device"].startswith("cuda")
    for name, value in a["model"].items():  # same seed, same device type: same weights
        torch.testing.assert_close(b["model"][name], value, rtol=0, atol=0)
    obs, _, _ = next(ReplayData(dataset, "valid", 0, input_keys("full")).ordered(16))
    on_cpu = load_policy(tmp_path / "a/checkpoint.pt", precision="fp32", device="cpu")[0](obs)
    monkeypatch.setattr(torch.backends.cudnn, "allow_tf32", False)  # fp32 convolutions (torch's default: TF32)
    on_gpu = load_policy(tmp_path / "a/checkpoint.pt", precision="fp32", device="cuda")[0](obs)
    np.testing.assert_allclose(on_cpu, on_gpu, rtol=0, atol=1e-4)  # fp32: only the order of sums differs
    if devices.bf16_supported("cuda"):
        bf16 = load_policy(tmp_path / "a/checkpoint.pt", precision="bf16", device="cuda")[0](obs)
        np.testing.assert_allclose(on_cpu, bf16, rtol=0, atol=6e-2)  # bf16 autocast: 8 mantissa bits


TINY_DIFFUSION = {"type": "perceiver_diffusion", "dim": 32, "heads": 4, "latents": 4, "latent_depth": 1,
                  "head_hidden": [16, 8, 32, 16], "down_dims": [16, 32], "groups": 4, "step_embed": 16,
                  "horizon": 4, "action_steps": 2}  # fmt: skip


def test_a_chunking_head_trains_on_chunks_of_the_same_rows(dataset):
    single = ReplayData(dataset, "train", 1, ("proprio",))
    chunked = ReplayData(dataset, "train", 1, ("proprio",), horizon=4)
    obs1, actions1, _ = single.batch(np.random.default_rng(0), 16)
    obs4, actions4, _ = chunked.batch(np.random.default_rng(0), 16)
    assert actions4.shape == (16, 4, 3) and actions4.dtype == np.float32
    np.testing.assert_array_equal(obs1["proprio"], obs4["proprio"])
    np.testing.assert_array_equal(actions1, actions4[:, 0])  # the chunk starts at the sampled step
    last = single.demos[0][0]
    t = len(last.actions) - 1
    _, chunks, is_pad = chunked._gather(np.array([[0, t], [0, t - 2]]), np.array([0, 0]))
    padded = np.repeat(last.actions[-1:], 4, axis=0).astype(np.float32)  # the last action, repeated
    np.testing.assert_array_equal(chunks[0], padded)  # at the replay's last step
    assert is_pad.tolist() == [[False, True, True, True], [False, False, False, True]]
    with pytest.raises(ValueError, match="horizon"):
        ReplayData(dataset, "train", 1, ("proprio",), horizon=0)


def test_max_pad_leaves_out_the_last_steps_of_each_demo_as_diffusion_policys_sampler(dataset):
    every = ReplayData(dataset, "train", 0, ("proprio",), horizon=4)
    bounded = ReplayData(dataset, "train", 0, ("proprio",), horizon=4, max_pad=1)
    lengths = [len(copies[0].actions) for copies in every.demos]
    assert len(every) == sum(lengths) and len(bounded) == sum(n - 2 for n in lengths)
    _, _, is_pad = bounded._gather(bounded.index, np.zeros(len(bounded), dtype=int))
    assert is_pad.sum(axis=1).max() == 1  # the canonical copy: at most max_pad padded steps
    with pytest.raises(ValueError, match="max_pad"):
        ReplayData(dataset, "train", 0, ("proprio",), horizon=4, max_pad=4)


def test_an_observation_horizon_gives_each_rows_last_steps_and_chunks_aligned_as_diffusion_policys(dataset):
    one = ReplayData(dataset, "train", 1, ("proprio", "ft_history"), horizon=4, max_pad=1)
    two = ReplayData(dataset, "train", 1, ("proprio", "ft_history"), horizon=4, max_pad=1, obs_horizon=2)
    demo = one.demos[0][0]
    n = len(demo.actions)
    assert len(two) == len(one) + len(one.demos)  # the chunk starts a step earlier: one more step per demo
    rows, copies = np.array([[0, 0], [0, 5], [0, n - 1]]), np.zeros(3, dtype=int)
    obs, chunks, is_pad = two._gather(rows, copies)
    assert obs["proprio"].shape == (6, 14) and obs["ft_history"].shape == (6, 32, 12)  # (B * 2, ...)
    want = demo.obs["proprio"][[0, 0, 4, 5, n - 2, n - 1]]  # t - 1, t; before the start, the first
    np.testing.assert_array_equal(obs["proprio"], want)
    # before the start: the first action, not padding
    np.testing.assert_array_equal(chunks[0], demo.actions[[0, 0, 1, 2]].astype(np.float32))
    np.testing.assert_array_equal(chunks[1], demo.actions[4:8].astype(np.float32))  # from t - 1
    assert is_pad.tolist()[0] == [False] * 4 and is_pad.tolist()[2] == [False, False, True, True]
    _, _, bounded = two._gather(two.index, np.zeros(len(two), dtype=int))
    assert bounded.sum(axis=1).max() == 1  # still at most max_pad steps past the end
    single_obs, single_chunks, _ = one._gather(rows, copies)  # horizon 1: the same rows as before
    np.testing.assert_array_equal(single_obs["proprio"], demo.obs["proprio"][[0, 5, n - 1]])
    with pytest.raises(ValueError, match="obs_horizon"):
        ReplayData(dataset, "train", 0, ("proprio",), horizon=4, obs_horizon=5)


def _resumes_to_the_same_weights(cfg, dataset, tmp_path, monkeypatch, carries):
    """A run killed at step 4 and rerun ends with the weights and metrics of an uninterrupted one;
    its resume checkpoint holds ``carries``, the final checkpoint does not."""
    first = loop.run(cfg, dataset, ENTRIES, tmp_path / "a")
    _kill_at_step_4(monkeypatch, cfg, dataset, tmp_path / "c")
    assert carries in torch.load(tmp_path / "c/resume.pt", weights_only=False)
    assert loop.run(cfg, dataset, ENTRIES, tmp_path / "c") == first
    for name, value in _weights(tmp_path / "a/checkpoint.pt").items():
        torch.testing.assert_close(_weights(tmp_path / "c/checkpoint.pt")[name], value, rtol=0, atol=0)
    assert (tmp_path / "a/metrics.jsonl").read_text() == (tmp_path / "c/metrics.jsonl").read_text()
    assert carries not in torch.load(tmp_path / "a/checkpoint.pt", weights_only=False)


def test_an_optimizer_schedule_warms_up_decays_and_resumes_to_the_same_weights(dataset, tmp_path, monkeypatch):
    optimizer = {"betas": [0.95, 0.999], "weight_decay": 1e-6, "schedule": "cosine", "warmup_steps": 2}
    cfg = _cfg(steps=6, optimizer=optimizer)
    trainer = loop.Trainer(cfg, dataset, ENTRIES)
    group = trainer.opt.param_groups[0]
    assert group["betas"] == (0.95, 0.999) and group["weight_decay"] == 1e-6
    rates = []
    for _ in range(6):
        rates.append(group["lr"])
        trainer.train_step()
    np.testing.assert_allclose(rates, [0, 5e-4, 1e-3, 0.5e-3 * (1 + np.cos(np.pi / 4)), 5e-4,
                                       0.5e-3 * (1 + np.cos(3 * np.pi / 4))], atol=1e-12)  # fmt: skip
    assert group["lr"] == 0.0  # cosine to zero at the last step
    _resumes_to_the_same_weights(cfg, dataset, tmp_path, monkeypatch, carries="schedule")
    with pytest.raises(ValueError, match="optimizer.schedule"):
        _cfg(optimizer={"schedule": "linear"})
    with pytest.raises(ValueError, match="betas"):
        _cfg(optimizer={"betas": [0.9, 1.0]})


def test_a_diffusion_run_is_deterministic_resumes_with_its_ema_and_selects_the_ema_weights(dataset, tmp_path,
                                                                                          monkeypatch):  # fmt: skip
    cfg = _cfg(model=TINY_DIFFUSION)
    _resumes_to_the_same_weights(cfg, dataset, tmp_path, monkeypatch, carries="ema")
    state = torch.load(tmp_path / "a/checkpoint.pt", weights_only=False)
    assert state["config"]["model"]["type"] == "perceiver_diffusion"
    # the selected weights are the EMA's: a plain run of the same steps ends elsewhere
    trainer = loop.Trainer(cfg, dataset, ENTRIES)
    for _ in range(state["selected"]["step"]):
        trainer.train_step()
    raw = trainer.model.state_dict()
    with trainer.averaged():
        averaged = {k: v.clone() for k, v in trainer.model.state_dict().items()}
    assert any(not torch.equal(raw[k], averaged[k]) for k in raw)
    for name, value in state["model"].items():
        torch.testing.assert_close(value, averaged[name], rtol=0, atol=0)
    policy, _ = load_policy(tmp_path / "a/checkpoint.pt", "fp32")
    assert type(policy).__name__ == "ChunkPolicy" and policy.model.action_steps == 2


def test_a_diffusion_head_with_two_observations_trains_and_its_checkpoint_acts(dataset, tmp_path):
    cfg = _cfg(model={**TINY_DIFFUSION, "obs_horizon": 2}, steps=3)
    trainer = loop.Trainer(cfg, dataset, ENTRIES)
    assert trainer.data.obs_horizon == 2 and trainer.valid.obs_horizon == 2
    loop.run(cfg, dataset, ENTRIES, tmp_path / "a")
    policy, state = load_policy(tmp_path / "a/checkpoint.pt", "fp32")
    assert state["model_config"]["obs_horizon"] == 2 and policy.offset == 1
    rng = np.random.default_rng(0)
    obs = {
        "proprio": rng.normal(0, 0.3, (2, 14)).astype(np.float32),
        "ft_history": rng.normal(0, 30, (2, 32, 12)).astype(np.float32),
        **{k: rng.integers(0, 255, (2, 84, 84, 3), dtype=np.uint8) for k in ("left_wrist_rgb", "right_wrist_rgb")},
    }
    actions = [policy.act(obs, [0, 1], [t, t]) for t in range(3)]
    assert all(a.shape == (2, 3) and np.abs(a).max() <= 1 for a in actions)
