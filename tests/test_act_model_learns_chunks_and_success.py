"""The ACT skill policy: a tiny one learns chunks that only its images tell apart, and its success
head separates the success-labelled frames; the KL term is there with the VAE only, a prediction
is deterministic (the latent is zeros); temporal ensembling is ACT's weighted mean; a checkpoint
round trip keeps the predictions and a wrong file is refused by name; configurations, the
augmentation and the normalisation's two parts behave; the CPU size stays small."""

from __future__ import annotations

import dataclasses
import json
import math
import re
from dataclasses import asdict
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import torch

from rhino_bt.checkpoint import CheckpointError, save_checkpoint
from rhino_bt.policies.act import (
    ACTConfig,
    ACTNormalisation,
    ACTPolicy,
    AugmentConfig,
    TemporalEnsembler,
    add_state_noise,
    augment_images,
    cpu_config,
    load_act,
    paper_config,
    save_act,
)
from rhino_bt.policies.act.modeling import ResNet18
from rhino_bt.signals import CameraSpec

torch.set_num_threads(1)

N, CHUNK, STATE, ACTIONS, SIZE = 4, 5, 3, 2, (24, 32)


TINY = ACTConfig(state_dim=STATE, action_dim=ACTIONS, image_views=("head",), image_size=SIZE, chunk_size=CHUNK,
                 dim_model=32, n_heads=4, dim_feedforward=64, n_encoder_layers=1, n_decoder_layers=1,
                 n_vae_encoder_layers=1, latent_dim=8, dropout=0.0)


def _tiny(**changes: Any) -> ACTConfig:
    return dataclasses.replace(TINY, **changes)


def _batch() -> dict[str, torch.Tensor]:
    """Four samples with the same state whose images differ by how much of them is lit; each has
    its own chunk, and the two most lit are labelled successes."""
    images = torch.zeros(N, 3, *SIZE)
    for i in range(N):
        images[i, :, :, : 8 * (i + 1) - 4] = 0.9
    images = (images + 0.05 * torch.rand(images.shape, generator=torch.Generator().manual_seed(1))).clamp(0, 1)
    k = torch.arange(float(CHUNK))
    action = torch.stack([torch.stack([(i - 1.5) * (1 + 0.2 * k), torch.cos(k + i)], -1) for i in range(N)])
    return {"observation.state": torch.zeros(N, STATE), "observation.images.head": images, "action": action,
            "action_is_pad": torch.zeros(N, CHUNK, dtype=torch.bool), "success": torch.tensor([0.0, 0.0, 1.0, 1.0])}


def _trained(steps: int, **changes: Any) -> tuple[ACTPolicy, list[dict[str, float]]]:
    torch.manual_seed(0)
    model = ACTPolicy(_tiny(**changes))
    batch = _batch()
    optimiser = torch.optim.AdamW(model.parameters(), lr=1e-3)
    model.train()
    history = []
    for _ in range(steps):
        loss, parts = model(batch)
        optimiser.zero_grad()
        loss.backward()
        optimiser.step()
        history.append(parts)
    return model, history


def test_a_tiny_act_learns_chunks_only_its_images_tell_apart_and_which_frames_succeed() -> None:
    model, history = _trained(150)
    assert history[-1]["l1"] < history[0]["l1"] / 10
    batch = _batch()
    actions, success = model.predict_chunk(batch)
    assert actions.shape == (N, CHUNK, ACTIONS) and success.shape == (N,)
    assert (actions - batch["action"]).abs().mean() < 0.15
    assert success[:2].max() < 0.5 < success[2:].min()
    assert model.training  # predict_chunk put the training mode back


def test_the_kl_term_is_zero_without_the_vae_and_positive_with_it() -> None:
    torch.manual_seed(0)
    batch = _batch()
    with_vae, without = ACTPolicy(_tiny(use_vae=True)).train(), ACTPolicy(_tiny(use_vae=False)).train()
    _, parts = with_vae(batch)
    assert parts["kl"] > 0
    _, parts = without(batch)
    assert parts["kl"] == 0.0 and set(parts) == {"l1", "kl", "success"}
    assert not hasattr(without, "vae_encoder")
    _, parts = with_vae.eval()(batch)  # a validation loss: the prior's zero latent, no KL
    assert parts["kl"] == 0.0


def test_a_prediction_is_deterministic_and_ignores_the_vae_encoder() -> None:
    torch.manual_seed(0)
    model = ACTPolicy(_tiny(dropout=0.1)).train()
    batch = _batch()
    first, p_first = model.predict_chunk(batch)
    second, p_second = model.predict_chunk(batch)
    assert torch.equal(first, second) and torch.equal(p_first, p_second)
    with torch.no_grad():
        for p in model.vae_encoder.parameters():
            p.add_(1.0)  # the latent at inference is zeros, whatever the encoder says
    third, _ = model.predict_chunk(batch)
    assert torch.equal(first, third)


def test_padded_actions_do_not_count_in_the_l1() -> None:
    torch.manual_seed(0)
    model = ACTPolicy(_tiny()).eval()
    batch = _batch()
    batch["action_is_pad"][:, 3:] = True
    _, clean = model(batch)
    batch["action"] = batch["action"].clone()
    batch["action"][:, 3:] = 1e6
    _, padded = model(batch)
    assert padded["l1"] == pytest.approx(clean["l1"])


def test_a_batch_without_a_view_or_of_another_width_is_refused_by_name() -> None:
    model = ACTPolicy(_tiny(image_views=("head", "wrist")))
    batch = _batch()
    with pytest.raises(ValueError, match=r"observation\.images\.wrist"):
        model.predict_chunk(batch)
    batch["observation.images.wrist"] = batch["observation.images.head"]
    actions, _ = model.predict_chunk(batch)
    assert actions.shape == (N, CHUNK, ACTIONS)
    batch["observation.state"] = torch.zeros(N, STATE + 1)
    with pytest.raises(ValueError, match=r"observation\.state"):
        model.predict_chunk(batch)


def test_the_resnet18_backbone_and_a_policy_of_the_state_alone_train_and_predict() -> None:
    torch.manual_seed(0)
    batch = _batch()
    resnet = ACTPolicy(_tiny(vision_backbone="resnet18", pre_norm=True, feedforward_activation="gelu")).train()
    assert isinstance(resnet.backbone, ResNet18) and resnet.backbone.feature_shape(SIZE) == (1, 1)
    loss, _ = resnet(batch)
    loss.backward()
    assert resnet.backbone.conv1.weight.grad is not None
    state_only = ACTPolicy(_tiny(image_views=()))
    assert state_only.n_image_tokens == 0 and not hasattr(state_only, "backbone")
    actions, success = state_only.predict_chunk({"observation.state": batch["observation.state"]})
    assert actions.shape == (N, CHUNK, ACTIONS) and success.shape == (N,)


def test_temporal_ensembling_of_equal_chunks_gives_the_chunk() -> None:
    ensembler = TemporalEnsembler(0.01, CHUNK)
    chunk = torch.tensor([[0.5, -2.0]]).expand(CHUNK, ACTIONS)
    for _ in range(2 * CHUNK):
        torch.testing.assert_close(ensembler.update(chunk), chunk[0])


def test_temporal_ensembling_is_the_exp_weighted_mean_with_the_oldest_weighted_most() -> None:
    coeff, chunk_size = 0.5, 3
    ensembler = TemporalEnsembler(coeff, chunk_size)
    rng = np.random.default_rng(0)
    chunks = rng.normal(size=(7, chunk_size, 2))
    for t in range(len(chunks)):
        got = ensembler.update(torch.as_tensor(chunks[t], dtype=torch.float32))
        # every chunk s still covering tick t, oldest first: its prediction for t
        predictions = [chunks[s, t - s] for s in range(max(0, t - chunk_size + 1), t + 1)]
        weights = np.exp(-coeff * np.arange(len(predictions)))
        expected = (weights[:, None] * np.array(predictions)).sum(0) / weights.sum()
        np.testing.assert_allclose(got.numpy(), expected, rtol=1e-5, atol=1e-6)
    ensembler.reset()
    fresh = torch.full((chunk_size, 2), 7.0)
    torch.testing.assert_close(ensembler.update(fresh), fresh[0])


def test_temporal_ensembling_keeps_batches_apart_and_refuses_another_chunk_length() -> None:
    ensembler = TemporalEnsembler(0.01, CHUNK)
    chunks = torch.stack([torch.zeros(CHUNK, ACTIONS), torch.ones(CHUNK, ACTIONS)])
    torch.testing.assert_close(ensembler.update(chunks), torch.tensor([[0.0, 0.0], [1.0, 1.0]]))
    with pytest.raises(ValueError, match="reset"):
        ensembler.update(chunks[0])
    with pytest.raises(ValueError, match=str(CHUNK)):
        ensembler.update(torch.zeros(CHUNK + 1, ACTIONS))


def _norm() -> ACTNormalisation:
    return ACTNormalisation.fit(np.random.default_rng(0).normal(size=(50, STATE)),
                                np.random.default_rng(1).normal(size=(50, CHUNK, ACTIONS)))


VIEW = CameraSpec(height=SIZE[0], width=SIZE[1])


def _save(path: Path, model: ACTPolicy) -> None:
    save_act(path, model, _norm(), skill="pick_can", state_joints=["a", "b", "c"], action_joints=["a", "b"],
             training={"steps": 3}, views=(VIEW,))


def test_a_saved_policy_loads_with_the_same_predictions_and_its_documents(tmp_path: Path) -> None:
    torch.manual_seed(0)
    model = ACTPolicy(_tiny())
    path = tmp_path / "pick_can.safetensors"
    _save(path, model)
    loaded = load_act(path, skill="pick_can")
    assert not loaded.model.training
    assert loaded.config == dataclasses.replace(model.config, use_vae=False)  # compact: no CVAE encoder
    assert loaded.skill == "pick_can" and loaded.training == {"steps": 3, "trained_with_vae": True}
    assert loaded.state_joints == ("a", "b", "c") and loaded.action_joints == ("a", "b")
    assert loaded.views == (VIEW,)  # the run asks its camera for the view it was trained on
    np.testing.assert_array_equal(loaded.norm.state.std, _norm().state.std)
    batch = _batch()
    for got, expected in zip(loaded.model.predict_chunk(batch), model.eval().predict_chunk(batch), strict=True):
        torch.testing.assert_close(got, expected, rtol=0, atol=5e-3)  # float16 weights
    full = tmp_path / "full.safetensors"
    save_act(full, model, _norm(), skill="pick_can", state_joints=["a", "b", "c"], action_joints=["a", "b"],
             training={}, views=(VIEW,), compact=False)
    assert path.stat().st_size < 0.6 * full.stat().st_size
    for got, expected in zip(load_act(full).model.predict_chunk(batch), model.predict_chunk(batch), strict=True):
        assert torch.equal(got, expected)  # the whole model, bit for bit
    with pytest.raises(CheckpointError, match=r"pick_can.*expected 'place_can'"):
        load_act(path, skill="place_can")


def test_a_file_of_another_kind_truncated_or_of_other_weights_is_refused_naming_it(tmp_path: Path) -> None:
    model = ACTPolicy(_tiny())
    other = tmp_path / "intention.safetensors"
    save_checkpoint(other, "intention", model.state_dict(), {"config": model.config.to_dict()})
    with pytest.raises(CheckpointError, match=re.escape(f"{other}: holds intention, expected 'act'")):
        load_act(other)
    good = tmp_path / "good.safetensors"
    _save(good, model)
    truncated = tmp_path / "truncated.safetensors"
    truncated.write_bytes(good.read_bytes()[: good.stat().st_size // 2])
    with pytest.raises(CheckpointError, match=re.escape(str(truncated))):
        load_act(truncated)
    mismatched = tmp_path / "mismatched.safetensors"
    save_checkpoint(mismatched, "act", ACTPolicy(_tiny(dim_model=64)).state_dict(), {
        "config": model.config.to_dict(), "normalisation": _norm().to_dict(), "training": {}, "skill": "pick_can",
        "joints": {"state": ["a", "b", "c"], "action": ["a", "b"]}, "views": [asdict(VIEW)]})
    with pytest.raises(CheckpointError, match=re.escape(f"{mismatched}: its weights do not fit")):
        load_act(mismatched)
    with pytest.raises(ValueError, match="3 action joints"):
        save_act(good, model, _norm(), skill="s", state_joints=["a", "b", "c"], action_joints=["a", "b", "c"],
                 training={}, views=(VIEW,))
    with pytest.raises(ValueError, match="views"):
        save_act(good, model, _norm(), skill="s", state_joints=["a", "b", "c"], action_joints=["a", "b"], training={})


def test_a_configuration_round_trips_through_json_and_bad_values_are_refused() -> None:
    config = cpu_config(13, 12, views=("head", "wrist"), image_size=(96, 128))
    again = ACTConfig.from_dict(json.loads(json.dumps(config.to_dict())))
    assert again == config and again.image_views == ("head", "wrist") and again.image_size == (96, 128)
    assert paper_config(13, 12).vision_backbone == "resnet18"
    for changes, message in (({"dim_model": 100, "n_heads": 8}, "divisible"),
                             ({"n_action_steps": 40}, "exceeds chunk_size"),
                             ({"vision_backbone": "vit"}, "vision_backbone"),
                             ({"n_action_steps": 5}, "temporal_ensemble_coeff"),
                             ({"image_views": ("head", "head")}, "twice"),
                             ({"chunk_size": 0}, "chunk_size")):
        with pytest.raises(ValueError, match=message):
            dataclasses.replace(config, **changes)
    with pytest.raises(ValueError, match="unknown fields"):
        ACTConfig.from_dict({**config.to_dict(), "lr": 1e-5})
    with pytest.raises(ValueError, match="not an ACT configuration"):
        ACTConfig.from_dict({"state_dim": 13})


def test_augmentation_is_seeded_keeps_shape_and_range_and_off_is_the_identity() -> None:
    images = torch.rand(6, 3, *SIZE, generator=torch.Generator().manual_seed(0))
    config = AugmentConfig(perspective_p=1.0, blur_p=1.0)
    first = augment_images(images, config, torch.Generator().manual_seed(3))
    second = augment_images(images, config, torch.Generator().manual_seed(3))
    other = augment_images(images, config, torch.Generator().manual_seed(4))
    assert torch.equal(first, second) and not torch.equal(first, other)
    assert first.shape == images.shape and first.dtype == images.dtype
    assert first.min() >= 0 and first.max() <= 1 and (first - images).abs().mean() > 0.01
    assert augment_images(images, AugmentConfig.off()) is images
    still = AugmentConfig(brightness=0, contrast=0, saturation=0, hue=0, degrees=0, translate=0, scale=0,
                          perspective=0, blur_p=0)
    torch.testing.assert_close(augment_images(images, still, torch.Generator().manual_seed(3)), images)
    state = torch.zeros(1000, STATE)
    noisy = add_state_noise(state, 0.1, torch.Generator().manual_seed(0))
    assert torch.equal(noisy, add_state_noise(state, 0.1, torch.Generator().manual_seed(0)))
    assert float(noisy.std()) == pytest.approx(0.1, rel=0.1)
    with pytest.raises(ValueError, match=r"AugmentConfig\.hue"):
        AugmentConfig(hue=0.7)


def test_the_normalisation_has_a_state_and_an_action_part_and_names_the_one_it_cannot_fit() -> None:
    states = np.random.default_rng(0).normal(2.0, 3.0, size=(200, STATE))
    actions = np.random.default_rng(1).normal(-1.0, 0.5, size=(200, CHUNK, ACTIONS))
    norm = ACTNormalisation.fit(states, actions)
    assert (norm.state.dim, norm.action.dim) == (STATE, ACTIONS)
    np.testing.assert_allclose(norm.action.normalise(actions).reshape(-1, ACTIONS).mean(0), 0.0, atol=1e-5)
    document = json.loads(json.dumps(norm.to_dict()))
    assert set(document) == {"state", "action"} and set(document["state"]) == {"mean", "std"}
    np.testing.assert_array_equal(ACTNormalisation.from_dict(document).action.std, norm.action.std)
    with pytest.raises(ValueError, match="state"):
        ACTNormalisation.fit(np.zeros((0, STATE)), actions)
    with pytest.raises(ValueError, match=r"actions: .*NaN"):
        ACTNormalisation.fit(states, np.full((2, ACTIONS), np.nan))
    identity = ACTNormalisation.identity(STATE, ACTIONS)
    np.testing.assert_array_equal(identity.action.unnormalise(actions), actions)


def test_the_cpu_size_is_small_and_the_papers_larger() -> None:
    cpu = ACTPolicy(cpu_config(13, 13, views=("head",), image_size=(120, 160)))
    cpu_params = sum(p.numel() for p in cpu.parameters())
    assert 2e6 < cpu_params < 8e6
    assert 0.3e6 < sum(p.numel() for p in cpu.backbone.parameters()) < 0.5e6
    assert cpu.backbone.feature_shape((120, 160)) == (8, 10) and cpu.n_image_tokens == 80
    with torch.device("meta"):  # the shapes without the memory or the initialisation
        paper = ACTPolicy(paper_config(13, 13))
    assert sum(p.numel() for p in paper.parameters()) > 5 * cpu_params
    assert math.isclose(cpu.config.temporal_ensemble_coeff or 0.0, 0.01) and cpu.config.n_action_steps == 1
    assert ACTConfig(13, 13) == cpu.config  # the dataclass's sizes are the CPU preset's
