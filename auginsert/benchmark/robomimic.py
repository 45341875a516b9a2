"""A policy trained by robomimic's own training code, on this workflow's data, in the benchmark.

robomimic 0.3.0 (Mandlekar et al., CoRL 2021) reads robomimic's HDF5 layout, ours
(:mod:`auginsert.dataset`). :func:`train` writes the ``mask/train`` demos' actions and low-dim
keys ``proprio`` (14) and ``ft_history`` (32 x 12, flattened by robomimic's observation encoder)
scaled as the workflow's BC-MLP scales them (``InputScaling`` fitted on them: robomimic 0.3.0's
own ``hdf5_normalize_obs`` fails on every batch, its shape check expecting unbatched
observations), fills a robomimic ``bc`` config (its defaults: actor MLP [1024, 1024], L2 loss,
Adam lr 1e-4) and runs ``robomimic.scripts.train.train`` on them, with
the gradient budget of the workflow's BC-MLP at the same scale (``steps`` x ``batch_size``), no
rollouts (robomimic's rollouts would build its own env from the file's env metadata; the
benchmark's held-out episodes evaluate it instead) and its last epoch's weights kept.
:func:`rollout_policy` loads the checkpoint with ``robomimic.utils.file_utils.policy_from_checkpoint``
and acts through robomimic's ``RolloutPolicy`` (``start_episode``, ``__call__`` on one
observation), one per episode row: the benchmark protocol (docs/benchmark.md) around robomimic's
rollout API.

torchvision: robomimic imports it, and the only wheel reachable for torch 2.13 (PyPI's 0.28.0) is
built against CUDA torch, so its compiled ops (``torchvision::nms`` and the detection ops, image
decoding) do not load beside the CPU torch. Its Python modules do (models, transforms), except
that its import registers a fake kernel for ``nms`` / ``qnms`` without checking that the ops
loaded. :func:`import_torchvision` declares those two schemas first (no kernel: calling them
still fails) when, and only when, the compiled ops are missing; nothing robomimic's BC uses calls
them. ``scripts/setup.sh`` installs torchvision and imageio into :data:`EXTRAS`, not into the
environment: there the same import error would break diffusers' import (the diffusion head's).
"""

from __future__ import annotations

import contextlib
import json
import logging
import pathlib
import shutil
import sys
from collections.abc import Mapping, Sequence

import numpy as np

log = logging.getLogger(__name__)
KEYS = ("proprio", "ft_history")  # the low-dim observation keys robomimic trains on
# torchvision and imageio for robomimic, apart from the environment (scripts/setup.sh): installed
# there, that torchvision's import would break diffusers' (the diffusion head) beside the CPU torch
EXTRAS = pathlib.Path(sys.prefix) / "robomimic-extras"
_LIBRARY = None  # the torch.library holding the schemas of import_torchvision (alive for the process)


def import_torchvision():
    """``import torchvision`` (:data:`EXTRAS` on ``sys.path`` after the environment's own), declaring the
    ``nms`` / ``qnms`` schemas first where its compiled ops cannot load (a CUDA-built wheel beside
    the CPU torch); the module."""
    global _LIBRARY
    if EXTRAS.is_dir() and str(EXTRAS) not in sys.path:
        sys.path.append(str(EXTRAS))  # last: what the environment itself has wins
    try:
        import torchvision
    except RuntimeError as err:
        if "torchvision::nms does not exist" not in str(err):
            raise
        for name in [m for m in sys.modules if m == "torchvision" or m.startswith("torchvision.")]:
            del sys.modules[name]  # the half-imported package
        import torch

        _LIBRARY = torch.library.Library("torchvision", "DEF")
        for schema in ("nms(Tensor dets, Tensor scores, float iou_threshold) -> Tensor",
                       "qnms(Tensor qdets, Tensor scores, float iou_threshold) -> Tensor"):  # fmt: skip
            _LIBRARY.define(schema)
        import torchvision

        log.warning("torchvision %s: its compiled ops did not load beside torch %s (a wheel built for another "
                    "torch); its Python modules are in use, its detection ops and image decoding are not",
                    torchvision.__version__, torch.__version__)  # fmt: skip
    return torchvision


@contextlib.contextmanager
def _threads(n: int):
    """robomimic's train() sets 2 torch threads; the job keeps its own ``n``."""
    import torch

    real = torch.set_num_threads
    torch.set_num_threads = lambda _: real(n)
    try:
        yield
    finally:
        torch.set_num_threads = real
        real(n)


def train(
    dataset: pathlib.Path, out: pathlib.Path, steps: int, batch_size: int, seed: int, lr: float = 1e-4,
    threads: int = 1, steps_per_epoch: int = 100, ft_std: str = "quantity",
) -> pathlib.Path:  # fmt: skip
    """Train robomimic's BC on the ``mask/train`` demos of ``dataset`` for ``steps`` gradient steps
    of ``batch_size``. Writes into the folder ``out``: ``inputs.hdf5`` (what robomimic reads: those
    demos' actions and low-dim keys, scaled as the workflow's BC-MLP scales them), ``scaling.json``
    (that scaling, which :class:`RobomimicPolicy` applies before robomimic's policy), ``model.pth``
    (robomimic's checkpoint of the last epoch), ``robomimic/`` (its experiment folder) and
    ``robomimic.log`` (what it prints); returns
    ``out / "model.pth"``."""
    import_torchvision()
    import torch
    from robomimic.config import config_factory
    from robomimic.scripts.train import train as robomimic_train

    out.mkdir(parents=True, exist_ok=True)
    inputs = out / "inputs.hdf5"
    scaling = write_inputs(dataset, inputs, ft_std)
    (out / "scaling.json").write_text(json.dumps(scaling.as_dict(), sort_keys=True))
    per_epoch = min(steps_per_epoch, steps)
    epochs = -(-steps // per_epoch)
    work = out / "robomimic"
    shutil.rmtree(work, ignore_errors=True)  # robomimic asks on stdin before reusing its folder
    config = config_factory("bc")
    with config.values_unlocked():
        config.experiment.name = "bc"
        config.experiment.validate = False  # the last epoch is kept; the benchmark's episodes judge it
        config.experiment.epoch_every_n_steps = per_epoch
        config.experiment.rollout.enabled = False
        config.experiment.render_video = False
        config.experiment.logging.terminal_output_to_txt = False
        config.experiment.logging.log_tb = False
        config.experiment.logging.log_wandb = False
        config.experiment.save.enabled = True
        config.experiment.save.every_n_epochs = epochs
        config.experiment.save.on_best_validation = False
        config.train.data = str(inputs)
        config.train.output_dir = str(work.resolve())  # robomimic puts a relative one under its package
        config.train.hdf5_filter_key = "train"
        config.train.hdf5_validation_filter_key = None
        config.train.hdf5_cache_mode = "all"
        config.train.hdf5_normalize_obs = False  # scaled in inputs.hdf5 (robomimic 0.3.0's fails on batches)
        config.train.dataset_keys = ["actions"]
        config.train.seq_length = 1
        config.train.frame_stack = 1
        config.train.num_data_workers = 0
        config.train.batch_size = batch_size
        config.train.num_epochs = epochs
        config.train.seed = seed
        config.algo.optim_params.policy.learning_rate.initial = lr
        config.observation.modalities.obs.low_dim = list(KEYS)
        config.observation.modalities.obs.rgb = []
    log.info("robomimic bc: %d epochs x %d steps x batch %d on %s", epochs, per_epoch, batch_size, dataset)
    # robomimic prints its config, model and every epoch's stats: into its own log, not the console
    with _threads(threads), open(out / "robomimic.log", "w") as text, contextlib.redirect_stdout(text):
        robomimic_train(config, device=torch.device("cpu"))
    found = sorted(work.glob(f"bc/*/models/model_epoch_{epochs}.pth"))
    if len(found) != 1:
        raise RuntimeError(f"robomimic's training left {len(found)} checkpoints of epoch {epochs} under {work}")
    shutil.copyfile(found[0], out / "model.pth")
    return out / "model.pth"


def write_inputs(dataset: pathlib.Path, path: pathlib.Path, ft_std: str):
    """The ``mask/train`` demos of ``dataset`` (every copy the mask lists) with their actions and
    :data:`KEYS` scaled by the :class:`~auginsert.models.InputScaling` fitted on them (as the
    workflow's trainer fits it); robomimic's layout, ``mask/train`` naming them all. Returns the scaling."""
    import h5py

    from auginsert import dataset as datasets
    from auginsert.models import InputScaling

    with h5py.File(dataset, "r") as src:
        names = datasets.masks(src)["train"]
        raw = {name: {key: src["data"][name]["obs"][key][()] for key in KEYS} for name in names}
        actions = {name: src["data"][name]["actions"][()] for name in names}
        env_args = src["data"].attrs["env_args"]
    scaling = InputScaling().fitted({key: np.concatenate([r[key] for r in raw.values()]) for key in KEYS}, ft_std)
    tmp = path.with_suffix(".tmp")
    with h5py.File(tmp, "w") as dst:
        data = dst.create_group("data")
        data.attrs["env_args"] = env_args
        for name in names:
            scaled = scaling(raw[name], KEYS)
            group = data.create_group(name)
            group.attrs["num_samples"] = len(actions[name])
            group.create_dataset("actions", data=actions[name])
            for key in KEYS:
                group.create_dataset(f"obs/{key}", data=scaled[key].numpy())
        data.attrs["total"] = sum(len(a) for a in actions.values())
        dst.create_dataset("mask/train", data=np.array(names, dtype="S"))
    tmp.replace(path)
    return scaling


class RobomimicPolicy:
    """robomimic's ``RolloutPolicy`` of a BC checkpoint, called on each row of the protocol's batch
    (BC keeps no state between steps; a recurrent checkpoint is refused: its hidden state would
    need one policy per row)."""

    modalities = "no_vision"

    def __init__(self, checkpoint: str) -> None:
        import_torchvision()
        import torch
        from robomimic.utils.file_utils import policy_from_checkpoint

        from auginsert.models import InputScaling

        scaling = pathlib.Path(checkpoint).with_name("scaling.json")
        if not scaling.exists():
            raise FileNotFoundError(f"{scaling}: the input scaling robomimic's policy was trained with "
                                    "(auginsert.benchmark.robomimic.train writes it beside model.pth)")  # fmt: skip
        self.scaling = InputScaling.from_dict(json.loads(scaling.read_text()))
        self.policy, ckpt = policy_from_checkpoint(ckpt_path=checkpoint, device=torch.device("cpu"))
        algo, rnn = ckpt["algo_name"], self.policy.policy.global_config.algo.rnn.enabled
        if algo != "bc" or rnn:
            raise ValueError(f"{checkpoint}: a robomimic {algo!r} checkpoint (rnn: {rnn}); this wrapper runs BC only")

    def reset(self, episode: int) -> None:
        self.policy.start_episode()

    def act(self, observations: Mapping[str, np.ndarray], episodes: Sequence[int]) -> np.ndarray:
        scaled = {key: value.numpy() for key, value in self.scaling(observations, KEYS).items()}
        rows = [self.policy({key: scaled[key][b] for key in KEYS}) for b in range(len(episodes))]
        return np.stack(rows).astype(np.float64)


def rollout_policy(checkpoint: str) -> RobomimicPolicy:
    """The factory: a robomimic checkpoint (``.pth``) as a benchmark policy."""
    return RobomimicPolicy(checkpoint)
