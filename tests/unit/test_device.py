"""The device setting (auginsert.utils.device): resolution, errors naming the key, precision, CPU checkpoints."""

import collections
import os

import pytest
import torch

from auginsert.config import EvaluateConfig, TrainConfig
from auginsert.utils import device as devices

CUDA = pytest.mark.skipif(not torch.cuda.is_available(), reason="CUDA is not available")
TRAIN = {"modalities": "no_vision", "k": 0, "seed": 0, "steps": 2, "batch_size": 4, "lr": 1e-3, "eval_every": 2,
         "rollout_episodes": 0, "rollout_seed": 5, "rollout_envs": 1, "rollout_workers": 0,
         "model": {"type": "perceiver_bc"}}  # fmt: skip


def test_cpu_and_auto_without_a_gpu_resolve_to_the_cpu(monkeypatch):
    assert devices.resolve_device("cpu", "train.device") == torch.device("cpu")
    monkeypatch.setattr(torch.cuda, "is_available", lambda: False)
    assert devices.resolve_device("auto", "train.device") == torch.device("cpu")


def test_cuda_without_a_gpu_is_a_clear_error_naming_the_key(monkeypatch):
    monkeypatch.setattr(torch.cuda, "is_available", lambda: False)
    monkeypatch.setenv("CUDA_VISIBLE_DEVICES", "")
    with pytest.raises(RuntimeError, match=r"evaluate\.device is 'cuda' but torch .* sees no GPU") as err:
        devices.resolve_device("cuda", "evaluate.device")
    assert "CUDA_VISIBLE_DEVICES=" in str(err.value) and "evaluate.device: auto" in str(err.value)


def test_an_unknown_device_is_refused_by_the_configs_naming_the_key():
    with pytest.raises(ValueError, match=r"train\.device must be one of auto, cpu, cuda, got 'gpu'"):
        TrainConfig.from_dict({**TRAIN, "device": "gpu"})
    with pytest.raises(ValueError, match=r"evaluate\.device must be one of auto, cpu, cuda, got 'cuda:1'"):
        EvaluateConfig.from_dict({"condition": "canonical", "episodes": 1, "seed": 0, "device": "cuda:1"})
    assert TrainConfig.from_dict(TRAIN).device == "auto" and TrainConfig.from_dict(TRAIN).rollout_episodes == 0
    with pytest.raises(ValueError, match="train.rollout_episodes must be >= 0"):
        TrainConfig.from_dict({**TRAIN, "rollout_episodes": -1})


def test_precision_follows_the_device(monkeypatch):
    cpu = torch.device("cpu")
    assert devices.use_bf16("bf16", cpu) and not devices.use_bf16("fp32", cpu)
    assert devices.use_bf16("auto", cpu) == devices.cpu_bf16_supported() == devices.bf16_supported(cpu)
    monkeypatch.setattr(torch.cuda, "is_bf16_supported", lambda including_emulation=True: False)
    assert not devices.use_bf16("auto", torch.device("cuda"))  # e.g. a V100: fp32 under auto
    assert devices.use_bf16("bf16", torch.device("cuda"))  # asked for explicitly


def test_a_onednn_cap_below_bf16_makes_auto_fp32(monkeypatch):
    cpu = torch.device("cpu")
    monkeypatch.delenv("DNNL_MAX_CPU_ISA", raising=False)
    for cap in ("AVX2", "avx512_core"):
        monkeypatch.setenv("ONEDNN_MAX_CPU_ISA", cap)
        assert not devices.cpu_bf16_supported() and not devices.use_bf16("auto", cpu)
        assert devices.use_bf16("bf16", cpu)  # asked for explicitly, it is still used
        assert "bf16 native: False" in devices.describe(cpu)
    monkeypatch.setenv("ONEDNN_MAX_CPU_ISA", "AVX512_CORE_AMX")  # a cap that keeps bf16 leaves the CPU's answer
    native = devices.cpu_bf16_supported()
    monkeypatch.delenv("ONEDNN_MAX_CPU_ISA")
    assert native == devices.cpu_bf16_supported()
    monkeypatch.setenv("DNNL_MAX_CPU_ISA", "AVX2")  # oneDNN's older name for the same cap
    assert not devices.cpu_bf16_supported()


def test_the_cpu_keeps_its_flags(monkeypatch):
    monkeypatch.delenv("CUBLAS_WORKSPACE_CONFIG", raising=False)
    before = (torch.backends.cudnn.deterministic, torch.are_deterministic_algorithms_enabled())
    devices.configure_determinism(torch.device("cpu"))
    assert (torch.backends.cudnn.deterministic, torch.are_deterministic_algorithms_enabled()) == before
    assert "CUBLAS_WORKSPACE_CONFIG" not in os.environ


def test_to_cpu_keeps_cpu_tensors_and_a_state_dicts_metadata():
    state = torch.nn.Linear(2, 3).state_dict()
    nested = {"model": state, "optimizer": {"state": {0: {"step": torch.tensor(1.0)}}, "groups": [{"lr": 1e-4}]}}
    out = devices.to_cpu(nested)
    assert out["model"]["weight"] is state["weight"]  # no copy on the CPU
    assert isinstance(out["model"], collections.OrderedDict) and out["model"]._metadata == state._metadata
    assert out["optimizer"]["groups"] == [{"lr": 1e-4}] and out is not nested
    assert devices.record(torch.device("cpu")) == {
        "device": "cpu",
        "torch": torch.__version__,
        "cpu": devices.cpu_name(),
    }
    assert devices.cpu_name().split(" (family")[0] != "unknown"  # this CPU named as the pages name one


@CUDA
def test_cuda_resolves_and_sets_the_determinism_flags():
    device = devices.resolve_device("auto", "train.device")
    assert device.type == "cuda" and devices.resolve_device("cuda", "train.device") == device
    devices.configure_determinism(device)
    assert torch.backends.cudnn.deterministic and not torch.backends.cudnn.benchmark
    assert torch.are_deterministic_algorithms_enabled() and os.environ["CUBLAS_WORKSPACE_CONFIG"]
    assert not torch.utils.deterministic.fill_uninitialized_memory
    assert "GiB" in devices.describe(device) and devices.record(device)["gpu"]
    x = devices.to_device(torch.arange(6, dtype=torch.uint8).numpy(), device)
    assert x.device == device and x.dtype == torch.uint8
    assert devices.to_cpu({"x": x})["x"].device.type == "cpu"
