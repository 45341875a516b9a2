"""Each model's entry at a scale: ``train.model`` or a head of ``train.heads``, the scale's fields over
its own, split into model fields, optimizer fields and a head's training budget."""

from __future__ import annotations

from collections.abc import Mapping

from auginsert.plan.scale import Scale


def _settings(config: Mapping, sizes: Scale, head: str) -> tuple[dict, dict]:
    """(model fields, optimizer fields) of ``train.model`` (``head`` ``""``) or a head, the scale's
    over its own (less a head's ``budget``: :func:`budget`)."""
    own = config["train"]["model"] if not head else config["train"]["heads"][head]
    scale = sizes.model if not head else sizes.heads.get(head, {})
    merged = {**own, **scale}
    optimizer = {**own.get("optimizer", {}), **scale.get("optimizer", {})}
    merged.pop("optimizer", None)
    merged.pop("budget", None)
    return merged, optimizer


def model(config: Mapping, sizes: Scale) -> dict:
    """``train.model`` with the scale's ``model`` fields over it (less ``optimizer``)."""
    return _settings(config, sizes, "")[0]


def optimizer(config: Mapping, sizes: Scale, head: str = "") -> dict:
    """The ``optimizer`` fields of ``train.model`` (``head`` ``""``) or of a head's entry, the scale's
    over them (a :class:`auginsert.config.OptimizerConfig`; ``{}``: the authors')."""
    return _settings(config, sizes, head)[1]


def budget(sizes: Scale, head: str = "") -> dict:
    """A head's own ``train_steps`` / ``eval_every`` at this scale (``scales.<scale>.heads.<head>.budget``;
    ``{}``: the scale's, as for ``train.model``)."""
    return dict(sizes.heads.get(head, {}).get("budget", {})) if head else {}


def head_model(config: Mapping, sizes: Scale, head: str = "") -> dict:
    """The model of a head: ``""`` is :func:`model`; an entry of ``train.heads`` is its type with
    :func:`model`'s encoder fields (those of ``EncoderConfig``: the same encoder at every head),
    then the entry's own fields and the scale's ``heads.<head>`` fields over them."""
    if not head:
        return model(config, sizes)
    heads = list(config["train"].get("heads", {}))
    if head not in heads:
        raise ValueError(f"head {head!r} is not an entry of train.heads {heads}")
    from auginsert.models.perceiver import encoder_fields  # torch: only where heads are configured

    return {"type": head, **encoder_fields(model(config, sizes)), **_settings(config, sizes, head)[0]}
