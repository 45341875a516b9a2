"""The authors' Perceiver-IO policy: parameter counts, ablations, scaling, torch's attention."""

import numpy as np
import pytest
import torch

from auginsert.models import InputScaling, PerceiverBC, PerceiverBCConfig, build_model, parameter_count


def test_parameter_counts_match_the_authors():
    # the authors' model: ~6.87 M tied / ~18.7 M untied, of which ~89 k is an unused depth embedding
    tied = parameter_count(PerceiverBC(PerceiverBCConfig()))
    untied = parameter_count(PerceiverBC(PerceiverBCConfig(tie_latent_blocks=False)))
    assert tied == pytest.approx(6.87e6 - 89e3, rel=0.01)
    assert untied == pytest.approx(18.7e6 - 89e3, rel=0.01)


def test_removed_modalities_are_not_built():
    no_vision = PerceiverBC(PerceiverBCConfig(modalities="no_vision"))
    assert not hasattr(no_vision, "patch_embed") and hasattr(no_vision, "ft_embed")
    no_touch = PerceiverBC(PerceiverBCConfig(modalities="no_touch"))
    assert not hasattr(no_touch, "ft_embed")
    no_prop = PerceiverBC(PerceiverBCConfig(modalities="no_prop"))
    assert not hasattr(no_prop, "prop") and no_prop.actor[0].in_features == 288
    assert PerceiverBC(PerceiverBCConfig()).actor[0].in_features == 320


def test_tied_blocks_share_weights():
    model = PerceiverBC(PerceiverBCConfig())
    assert len(model.latent_blocks) == 1
    assert len(PerceiverBC(PerceiverBCConfig(tie_latent_blocks=False)).latent_blocks) == 6


def test_scaling_keeps_the_failure_range_visible():
    ft = np.zeros((1, 32, 12), dtype=np.float32)
    ft[0, -1, 3] = 4.0  # 4 N m: saturated by the authors' /2 and clip 1, visible here
    ft[0, -1, 0] = 150.0
    scaled = InputScaling()({"ft_history": ft}, ("ft_history",))["ft_history"]
    assert scaled[0, -1, 3] == pytest.approx(4.0 / 6.0) and scaled[0, -1, 0] == pytest.approx(1.5)
    img = InputScaling()({"left_wrist_rgb": np.full((2, 84, 84, 3), 255, np.uint8)}, ("left_wrist_rgb",))
    assert img["left_wrist_rgb"].shape == (2, 3, 84, 84) and float(img["left_wrist_rgb"].max()) == 1.0


def test_config_errors_name_the_field():
    with pytest.raises(ValueError, match="modalities must be one of"):
        PerceiverBCConfig(modalities="no_sight")
    with pytest.raises(ValueError, match=r"unknown key\(s\) \['depth'\]"):
        build_model({"type": "perceiver_bc", "depth": 6})
    with pytest.raises(KeyError, match="unknown model type"):
        build_model({"type": "transformer"})


def test_attention_uses_torchs_kernel(monkeypatch):
    calls = []
    real = torch.nn.functional.scaled_dot_product_attention
    monkeypatch.setattr(
        torch.nn.functional, "scaled_dot_product_attention", lambda *a, **k: calls.append(1) or real(*a, **k)
    )
    model = PerceiverBC(PerceiverBCConfig(modalities="no_vision"))
    model(InputScaling()({"ft_history": np.zeros((1, 32, 12), np.float32), "proprio": np.zeros((1, 14), np.float32)},
                         ("ft_history", "proprio")))  # fmt: skip
    assert len(calls) == 1 + 6  # one cross-attention + six latent self-attentions


def test_proprio_is_relative_to_the_insertion_point_so_bf16_keeps_millimetres():
    from auginsert.env import constants as const

    assert np.allclose(InputScaling().proprio_origin_m, const.INSERTION_POINT)
    prop = np.zeros((2, 14), np.float32)
    prop[:, [2, 9]] = const.INSERTION_POINT[2]
    prop[1, 2] += 0.001  # the peg arm 1 mm higher
    raw = torch.from_numpy(prop).bfloat16()
    assert raw[0, 2] == raw[1, 2]  # raw heights round to the same bf16 value (3.9 mm steps)
    scaled = InputScaling()({"proprio": prop}, ("proprio",))["proprio"]
    assert scaled[1, 2].bfloat16().float() == pytest.approx(0.001, rel=0.01)
    assert scaled[0, 2] == 0.0 and scaled[0, 9] == 0.0
    assert torch.equal(scaled[:, [3, 4, 5, 6]], torch.from_numpy(prop[:, [3, 4, 5, 6]]))  # quaternions untouched


def test_scaling_of_an_older_checkpoint_keeps_raw_proprio_and_no_normalisation():
    raw = {"force_n": 100.0, "torque_nm": 6.0, "clip": 2.0, "image": 255.0}  # before proprio_origin_m
    assert InputScaling.from_dict(raw).proprio_origin_m == (0.0, 0.0, 0.0)
    centred = InputScaling.from_dict({**raw, "proprio_origin_m": [0.0, 0.0, 0.625]})  # before normalisation
    assert centred.proprio_origin_m == (0.0, 0.0, 0.625) and not centred.normalize and centred.version == 1
    assert InputScaling.from_dict(InputScaling().as_dict()) == InputScaling()


def test_patch_embedding_is_the_conv_as_one_matrix_product():
    model = PerceiverBC(PerceiverBCConfig())
    image = torch.rand(3, 3, 84, 84)
    conv = model.patch_embed(image).flatten(2).transpose(1, 2)  # the conv it replaces, same weights
    assert torch.allclose(model.embed_patches(image), conv, atol=1e-5)


def test_cpu_attention_backend_gives_the_flash_kernels_result(monkeypatch):
    from torch.nn.attention import SDPBackend, sdpa_kernel

    from auginsert.models import perceiver

    torch.manual_seed(0)
    attn = PerceiverBC(PerceiverBCConfig()).cross.attn
    x, context = torch.randn(4, 8, 384), torch.randn(4, 104, 384)
    chosen = attn(x, context)  # the math backend on CPU
    monkeypatch.setattr(perceiver, "sdpa_kernel", lambda _: sdpa_kernel(SDPBackend.FLASH_ATTENTION))
    assert torch.allclose(chosen, attn(x, context), atol=1e-5)  # flash: torch's own choice on CPU
