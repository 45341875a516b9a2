"""The torch device of training and evaluation: resolved once from config, with its precision and flags.

``device`` in config (``train.device``, ``evaluate.device``) is ``auto`` (CUDA when torch sees a
GPU, else the CPU), ``cpu`` or ``cuda``; :func:`resolve_device` turns it into a ``torch.device``
once per run, and the run records the result (log, checkpoint provenance, evaluation sidecar).
bf16 autocast is used where the device runs it natively: CUDA GPUs that report bf16 support
(Ampere and later), CPUs with AMX or AVX512-bf16. On CUDA :func:`configure_determinism` sets the
flags that make a run repeatable on the same GPU model and software (README, "Devices").
"""

from __future__ import annotations

import copy
import os
import pathlib

import numpy as np
import torch

from auginsert.config import DEVICES, check_choice

# cuBLAS reproducibility (CUDA docs, "Results reproducibility"): a fixed workspace per stream, read
# when cuBLAS initialises, so it must be in the environment before the first matrix product.
CUBLAS_WORKSPACE = ":4096:8"


def check_setting(setting: str, key: str) -> None:
    """Raise ValueError unless ``setting`` is one of :data:`auginsert.config.DEVICES` (``key`` names the
    config field)."""
    check_choice(setting, DEVICES, key)


def resolve_device(setting: str, key: str) -> torch.device:
    """The device a run uses for ``setting`` (``auto``, ``cpu`` or ``cuda``).

    Args:
        setting: the config value.
        key: the config field it came from (``train.device``), named in errors.

    Raises:
        ValueError: ``setting`` is not a known device.
        RuntimeError: ``cuda`` was asked for but torch sees no usable GPU (a CPU-only build, no
            driver, or ``CUDA_VISIBLE_DEVICES`` hiding every GPU).
    """
    check_setting(setting, key)
    if setting == "cpu" or (setting == "auto" and not torch.cuda.is_available()):
        return torch.device("cpu")
    if not torch.cuda.is_available():
        build = f"CUDA {torch.version.cuda}" if torch.version.cuda else "a CPU-only build"
        raise RuntimeError(
            f"{key} is 'cuda' but torch {torch.__version__} ({build}) sees no GPU "
            f"(CUDA_VISIBLE_DEVICES={os.environ.get('CUDA_VISIBLE_DEVICES', '<unset>')}); "
            f"set {key}: auto to fall back to the CPU, or cpu"
        )
    return torch.device("cuda", torch.cuda.current_device())


def cpu_name() -> str:
    """This CPU as the measurement pages name it: model, family and its widest matrix ISA
    (``AMD EPYC (family 26, avx512_bf16)``), from ``/proc/cpuinfo``; ``unknown`` without it."""
    try:
        info = pathlib.Path("/proc/cpuinfo").read_text()
    except OSError:
        return "unknown"
    fields = dict(line.split(":", 1) for line in info.split("\n\n", 1)[0].splitlines() if ":" in line)
    fields = {k.strip(): v.strip() for k, v in fields.items()}
    flags = set(fields.get("flags", "").split())
    isa = next((f for f in ("amx_bf16", "avx512_bf16", "avx512f", "avx2") if f in flags), "no AVX2")
    return f"{fields.get('model name', 'unknown')} (family {fields.get('cpu family', '?')}, {isa})"


# oneDNN's ISA caps (``ONEDNN_MAX_CPU_ISA``, oneDNN's "CPU dispatcher control") below its bf16
# instructions: under one of them oneDNN's matrix products emulate bf16, slower than
# fp32 (one evaluation job took 303 CPU s in bf16 under ``AVX2`` on a Zen 5, 205 in fp32).
ONEDNN_ISAS_WITHOUT_BF16 = frozenset({"SSE41", "AVX", "AVX2", "AVX2_VNNI", "AVX2_VNNI_2", "AVX512_CORE",
                                      "AVX512_CORE_VNNI"})  # fmt: skip


def cpu_bf16_supported() -> bool:
    """AMX or AVX512-bf16 on this CPU and not capped away (bf16 autocast then runs ~1.7x faster than
    fp32 there). A CPU whose oneDNN is capped below bf16 (``ONEDNN_MAX_CPU_ISA=AVX2``, the AVX2
    approximation of the README) counts as without it, so ``precision: auto`` picks fp32 as it would
    on an AVX2 machine."""
    cap = (os.environ.get("ONEDNN_MAX_CPU_ISA") or os.environ.get("DNNL_MAX_CPU_ISA") or "").strip().upper()
    if cap in ONEDNN_ISAS_WITHOUT_BF16:
        return False
    try:
        flags = pathlib.Path("/proc/cpuinfo").read_text()
    except OSError:
        return False
    return "amx_bf16" in flags or "avx512_bf16" in flags


def bf16_supported(device: torch.device | str = "cpu") -> bool:
    """Whether bf16 autocast runs natively on ``device`` (precision ``auto`` uses it then)."""
    device = torch.device(device)
    if device.type == "cuda":
        return torch.cuda.is_bf16_supported(including_emulation=False)
    return cpu_bf16_supported()


def use_bf16(precision: str, device: torch.device) -> bool:
    """bf16 autocast for a precision setting (``auto``, ``bf16``, ``fp32``) on ``device``: the one
    place the bf16 choice is made (training, selection rollouts and evaluation all call it)."""
    return precision == "bf16" or (precision == "auto" and bf16_supported(device))


def autocast(device: torch.device, bf16: bool) -> torch.autocast:
    """bf16 autocast on ``device`` (a no-op context when ``bf16`` is False)."""
    return torch.autocast(device.type, dtype=torch.bfloat16, enabled=bf16)


def configure_determinism(device: torch.device) -> None:
    """On CUDA: deterministic cuDNN and cuBLAS, deterministic algorithms where torch has them.

    ``torch.use_deterministic_algorithms(True, warn_only=True)`` picks deterministic kernels where
    torch has a choice and logs a warning (not an error) for an op that has none, so the job log
    names any op that can still make two runs differ (new memory is not filled). TF32 stays at
    torch's defaults (off for matrix products, on for cuDNN convolutions: deterministic, but not
    fp32 precision). The CPU is left as it always was (deterministic for a fixed thread count).
    """
    if device.type != "cuda":
        return
    os.environ.setdefault("CUBLAS_WORKSPACE_CONFIG", CUBLAS_WORKSPACE)
    torch.backends.cudnn.deterministic = True
    torch.backends.cudnn.benchmark = False
    torch.use_deterministic_algorithms(True, warn_only=True)
    # Deterministic mode would also fill every new tensor (one more kernel per allocation); nothing
    # here reads memory before writing it, so the fill buys no reproducibility.
    torch.utils.deterministic.fill_uninitialized_memory = False


def describe(device: torch.device) -> str:
    """One line for the job log: the device, and on CUDA the GPU's name, memory and software."""
    if device.type != "cuda":
        return f"cpu ({torch.get_num_threads()} torch threads, bf16 native: {cpu_bf16_supported()})"
    props = torch.cuda.get_device_properties(device)
    return (
        f"{device} ({props.name}, {props.total_memory / 2**30:.0f} GiB, compute capability "
        f"{props.major}.{props.minor}, CUDA {torch.version.cuda}, cuDNN {torch.backends.cudnn.version()}, "
        f"bf16 native: {bf16_supported(device)})"
    )


def record(device: torch.device) -> dict:
    """The device as a run's provenance records it (checkpoint, evaluation sidecar)."""
    out = {"device": str(device), "torch": torch.__version__, "cpu": cpu_name()}
    if device.type == "cuda":
        out |= {"gpu": torch.cuda.get_device_name(device), "cuda": torch.version.cuda}
    return out


def to_device(value: np.ndarray | torch.Tensor, device: torch.device | None) -> torch.Tensor:
    """An array or tensor as a tensor on ``device`` in its own dtype (None: where it is; an array on
    the CPU is not copied). CPU to CUDA goes through pinned memory without blocking the host."""
    x = value if isinstance(value, torch.Tensor) else torch.as_tensor(np.asarray(value))
    if device is None or x.device == device:
        return x
    if device.type == "cuda" and x.device.type == "cpu":
        return x.pin_memory().to(device, non_blocking=True)
    return x.to(device)


def to_cpu(value):
    """``value`` with every tensor in nested dicts / lists / tuples on the CPU, so a checkpoint written
    on a GPU loads on a CPU-only machine. CPU tensors are kept as they are (not copied), and a dict
    keeps its type and attributes (a state dict's ``_metadata``)."""
    if isinstance(value, torch.Tensor):
        return value if value.device.type == "cpu" else value.detach().cpu()
    if isinstance(value, dict):
        out = copy.copy(value)
        for key, item in value.items():
            out[key] = to_cpu(item)
        return out
    if isinstance(value, list | tuple):
        return type(value)(to_cpu(v) for v in value)
    return value
