"""The variation gallery (like paper Fig. 2): per factor, a few training and evaluation instances,
each as both wrist views and a close third-person view, in one PNG grid."""

from __future__ import annotations

import pathlib

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from auginsert.env import InitialCondition, InsertionEnv  # noqa: E402
from auginsert.env import constants as const  # noqa: E402
from auginsert.env.gallery import free_view  # noqa: E402
from auginsert.utils.seeding import episode_rng  # noqa: E402
from auginsert.variations.catalog import Catalog  # noqa: E402

START = InitialCondition((0.02, 0.0, -0.02), (0.5, 0.5, 0.5))


def _third_person(env: InsertionEnv, size: tuple[int, int] = (84, 112)) -> np.ndarray:
    return free_view(env, size, const.INSERTION_POINT, 0.55, 150.0, -25.0)


def instance_views(env: InsertionEnv, catalog: Catalog, factor: str, split: str, index: int, seed: int) -> list:
    """Left wrist, right wrist and third-person images of one instance of ``factor``."""
    varset = catalog.eval_condition(factor) if split == "eval" else _train_of(catalog, factor)
    values = varset.sample(episode_rng(seed, "gallery", index, 0 if split == "train" else 1))
    varset.apply(env, values)
    obs = env.reset(START)
    return [obs["left_wrist_rgb"], obs["right_wrist_rgb"], _third_person(env)]


def _train_of(catalog: Catalog, factor: str):
    from auginsert.variations.base import VariationSet

    return VariationSet.from_entries(f"{factor}:train", catalog.factors[factor].entries("train"))


def render_variation_gallery(catalog: Catalog, path: pathlib.Path, instances: int = 3, seed: int = 0) -> pathlib.Path:
    """Write the PNG: rows = factor x (train, eval), columns = instances x (left, right, third person)."""
    env = InsertionEnv(seed=seed)
    rows = [("canonical", "train")] + [(f, s) for f in catalog.factors for s in ("train", "eval")]
    fig, axes = plt.subplots(len(rows), 3 * instances, figsize=(1.25 * 3 * instances, 1.05 * len(rows)), dpi=120)
    for r, (factor, split) in enumerate(rows):
        for i in range(instances):
            if factor == "canonical":
                env.clear_variations()
                obs = env.reset(START)
                views = [obs["left_wrist_rgb"], obs["right_wrist_rgb"], _third_person(env)]
            else:
                views = instance_views(env, catalog, factor, split, i, seed)
            for v, image in enumerate(views):
                ax = axes[r, 3 * i + v]
                ax.imshow(image, interpolation="nearest")
                ax.set_xticks([])
                ax.set_yticks([])
                if r == 0:
                    ax.set_title(["left wrist", "right wrist", "scene"][v], fontsize=6)
            axes[r, 0].set_ylabel(f"{factor}\n{split}", fontsize=6)
    env.clear_variations()
    env.close()
    # the title, then a "sample i" header over each instance's three views, then the view names:
    # each in its own band above the grid, so none overprints another
    fig.tight_layout(pad=0.3, rect=(0, 0, 1, 1 - 0.5 / len(rows)))
    top = axes[0, 0].get_position().y1
    for i in range(instances):
        left, right = axes[0, 3 * i].get_position().x0, axes[0, 3 * i + 2].get_position().x1
        fig.text((left + right) / 2, top + 0.16 / len(rows), f"sample {i + 1} (its own seed)", ha="center",
                 va="bottom", fontsize=6.5, weight="bold")  # fmt: skip
    fig.suptitle("Task variations: training and evaluation instances per factor", fontsize=8, y=0.999, va="top")
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)
    plt.close(fig)
    return path
