"""The interactive-motion diffusion model: a tiny one learns a future that only the intention tells
apart and DDIM with guidance reproduces it, another intention giving another future; the class
dropout really trains the null embedding; guidance is the affine mix of the two branches; sampling
is deterministic under a seeded generator; the baselines without diffusion and without human
motion behave as named; the model takes and gives raw values and its state_dict carries the
normalisation; the cosine schedule, the DDIM steps and the velocity loss are what the paper says;
configurations round-trip and bad ones are refused."""

from __future__ import annotations

import dataclasses
import json
import statistics
import time
from typing import Any

import numpy as np
import pytest
import torch
import torch.nn.functional as F

from rhino_bt.normalisation import Normalisation
from rhino_bt.policies.diffusion import (
    NULL_CLASS,
    MotionBatch,
    MotionDiffusion,
    MotionDiffusionConfig,
    MotionNormalisation,
    cosine_alpha_bar,
    cpu_config,
    ddim_timesteps,
    motion_loss,
    paper_config,
    zero_velocity,
)

torch.set_num_threads(1)

HISTORY, HORIZON, ROBOT, HUMAN, OCCUPANCY, CLASSES = 4, 3, 3, 5, 2, 3
OFFSETS = torch.tensor([[1.0, 0.0, -1.0], [-1.0, 1.0, 0.0], [0.0, -1.0, 1.0]])
"""Each class's offset of the future from the last robot frame; any two differ by 1 or 2 per joint."""

TINY = MotionDiffusionConfig(
    human_dim=HUMAN, robot_dim=ROBOT, occupancy_dim=OCCUPANCY, n_classes=CLASSES, history=HISTORY, horizon=HORIZON,
    dim_model=32, n_heads=4, n_layers=2, dim_feedforward=64, dropout=0.0, diffusion_steps=20, sampling_steps=5,
    guidance_scale=2.0, class_dropout=0.1,
)


def _tiny(**changes: Any) -> MotionDiffusionConfig:
    return dataclasses.replace(TINY, **changes)


def _windows(n: int, seed: int, intention: torch.Tensor | None = None) -> MotionBatch:
    """``n`` toy windows: a random walk of the robot around a random pose, random human frames and
    occupancy, and a future that holds the last robot frame plus the intention's offset."""
    g = torch.Generator().manual_seed(seed)
    robot = torch.cumsum(0.1 * torch.randn(n, HISTORY, ROBOT, generator=g), 1) + torch.randn(n, 1, ROBOT, generator=g)
    human = torch.randn(n, HISTORY, HUMAN, generator=g)
    classes = torch.randint(0, CLASSES, (n,), generator=g) if intention is None else intention
    occupancy = F.one_hot(torch.randint(0, OCCUPANCY, (n,), generator=g), OCCUPANCY).float()
    return MotionBatch(human, robot, occupancy, classes, _target(robot, classes))


def _target(robot: torch.Tensor, intention: torch.Tensor) -> torch.Tensor:
    return robot[:, -1:] + OFFSETS[intention].unsqueeze(1).expand(-1, HORIZON, -1)


def _rows(batch: MotionBatch, index: torch.Tensor) -> MotionBatch:
    assert batch.human is not None
    return MotionBatch(batch.human[index], batch.robot[index], batch.occupancy[index], batch.intention[index],
                       batch.future[index])


def _fitted(config: MotionDiffusionConfig, data: MotionBatch) -> MotionDiffusion:
    assert data.human is not None
    return MotionDiffusion(config, MotionNormalisation.fit(data.human, torch.cat([data.robot, data.future], 1)))


def _train(config: MotionDiffusionConfig, steps: int) -> tuple[MotionDiffusion, list[float]]:
    torch.manual_seed(0)
    data = _windows(256, seed=1)
    model = _fitted(config, data)
    optimiser = torch.optim.AdamW(model.parameters(), lr=3e-3, weight_decay=0.0)
    g = torch.Generator().manual_seed(2)
    model.train()
    history = []
    for _ in range(steps):
        loss = model.loss(_rows(data, torch.randint(0, 256, (64,), generator=g)), generator=g)
        optimiser.zero_grad()
        loss["total"].backward()
        optimiser.step()
        history.append(float(loss["total"].detach()))
    return model, history


def _nearest_class(predicted: torch.Tensor, robot: torch.Tensor) -> torch.Tensor:
    """(B,) the class whose target is nearest each predicted future."""
    errors = torch.stack([(predicted - _target(robot, torch.full((len(robot),), k))).abs().mean((1, 2))
                          for k in range(CLASSES)], dim=1)
    return errors.argmin(dim=1)


@pytest.fixture(scope="module")
def trained() -> MotionDiffusion:
    model, history = _train(TINY, steps=400)
    assert np.mean(history[-20:]) < 0.1 * np.mean(history[:5])
    return model


@pytest.fixture(scope="module")
def trained_without_diffusion() -> tuple[MotionDiffusion, list[float]]:
    return _train(_tiny(use_diffusion=False), steps=300)


def _sample(model: MotionDiffusion, batch: MotionBatch, seed: int = 0, **kwargs: Any) -> torch.Tensor:
    return model.sample(batch.human, batch.robot, batch.occupancy, batch.intention,
                        generator=torch.Generator().manual_seed(seed), **kwargs)


def test_the_cosine_schedule_falls_monotonically_from_almost_one_to_almost_zero() -> None:
    alpha_bar = cosine_alpha_bar(300)
    assert alpha_bar.shape == (300,)
    assert bool((alpha_bar[1:] < alpha_bar[:-1]).all())
    assert 0.999 < float(alpha_bar[0]) < 1.0
    assert 0.0 < float(alpha_bar[-1]) < 1e-4
    # Half way through, the cosine schedule keeps about half the signal (a linear one keeps almost none).
    assert 0.4 < float(alpha_bar[149]) < 0.6
    with pytest.raises(ValueError, match="at least one step"):
        cosine_alpha_bar(0)


def test_ddim_visits_evenly_spaced_trailing_steps_from_the_last() -> None:
    steps = ddim_timesteps(300, 30)
    assert steps.tolist() == list(range(299, 0, -10))
    assert ddim_timesteps(20, 5).tolist() == [19, 15, 11, 7, 3]
    assert ddim_timesteps(7, 7).tolist() == [6, 5, 4, 3, 2, 1, 0]
    assert ddim_timesteps(300, 1).tolist() == [299]
    for bad in (0, 301):
        with pytest.raises(ValueError, match="DDIM takes 1 to 300 steps"):
            ddim_timesteps(300, bad)


def test_the_velocity_loss_charges_an_offset_at_the_first_future_frame_only() -> None:
    g = torch.Generator().manual_seed(0)
    target = torch.randn(2, HORIZON, ROBOT, generator=g)
    last = torch.randn(2, ROBOT, generator=g)
    perfect = motion_loss(target, target, last, velocity_weight=5.0)
    assert all(float(v) == 0.0 for v in perfect.values())
    # A constant offset c is a wrong position on every frame but a wrong velocity on the first
    # only (the jump from the last history frame): recon c², velocity c² / F.
    c = 0.3
    shifted = motion_loss(target + c, target, last, velocity_weight=5.0)
    assert float(shifted["recon"]) == pytest.approx(c**2, rel=1e-5)
    assert float(shifted["velocity"]) == pytest.approx(c**2 / HORIZON, rel=1e-5)
    assert float(shifted["total"]) == pytest.approx(c**2 + 5.0 * c**2 / HORIZON, rel=1e-5)
    # A future that continues the history's motion with the right steps but from the wrong
    # anchor is not free either: the loss reads the velocity against the last history frame.
    assert float(motion_loss(target, target, last + c, velocity_weight=1.0)["velocity"]) == 0.0
    drift = torch.arange(1, HORIZON + 1, dtype=torch.float32).view(1, -1, 1) * 0.1
    ramp = motion_loss(target + drift, target, last, velocity_weight=1.0)
    assert float(ramp["velocity"]) == pytest.approx(0.01, rel=1e-5)


def test_the_loss_of_a_fresh_model_is_finite_and_adds_the_weighted_velocity() -> None:
    torch.manual_seed(0)
    data = _windows(8, seed=3)
    for config in (TINY, _tiny(use_diffusion=False), _tiny(use_human=False), _tiny(velocity_weight=0.0)):
        parts = _fitted(config, data).loss(data, generator=torch.Generator().manual_seed(0))
        assert set(parts) == {"total", "recon", "velocity"}
        parts = {k: v.detach() for k, v in parts.items()}
        assert all(v.ndim == 0 and bool(torch.isfinite(v)) for v in parts.values())
        assert float(parts["velocity"]) > 0
        assert float(parts["total"]) == pytest.approx(
            float(parts["recon"]) + config.velocity_weight * float(parts["velocity"]), rel=1e-5)


def test_a_tiny_model_learns_the_intentions_offset_and_guided_ddim_reproduces_it(trained: MotionDiffusion) -> None:
    test = _windows(96, seed=7)
    predicted = _sample(trained, test)
    assert predicted.shape == (96, HORIZON, ROBOT)
    error = (predicted - test.future).abs()
    # Two classes' offsets differ by at least 1 on every joint they differ on.
    assert float(error.mean()) < 0.2
    assert float((_nearest_class(predicted, test.robot) == test.intention).float().mean()) >= 0.95
    # The history alone does not say the offset: the zero-velocity baseline is off by it.
    assert float((zero_velocity(test.robot, HORIZON) - test.future).abs().mean()) > 0.5


def test_another_intention_gives_that_intentions_future(trained: MotionDiffusion) -> None:
    test = _windows(96, seed=7)
    other = (test.intention + 1) % CLASSES
    predicted = trained.sample(test.human, test.robot, test.occupancy, other,
                               generator=torch.Generator().manual_seed(0))
    assert float((predicted - test.future).abs().mean()) > 0.5
    assert float((_nearest_class(predicted, test.robot) == other).float().mean()) >= 0.95


def test_class_dropout_really_replaces_the_intention_by_the_null_embedding_in_training() -> None:
    data = _windows(64, seed=3)

    def null_gradient(config: MotionDiffusionConfig, training: bool) -> float:
        torch.manual_seed(0)
        model = _fitted(config, data)
        model.train(training)
        model.loss(data, generator=torch.Generator().manual_seed(0))["total"].backward()
        grad = model.denoiser.null_class_embedding.grad
        return 0.0 if grad is None else float(grad.abs().sum())

    assert null_gradient(_tiny(class_dropout=0.1), training=True) > 0
    assert null_gradient(_tiny(class_dropout=0.0), training=True) == 0.0
    # A validation loss (eval mode) sees every intention.
    assert null_gradient(_tiny(class_dropout=0.1), training=False) == 0.0


def test_sampling_is_deterministic_under_a_seeded_generator_and_restores_training_mode() -> None:
    torch.manual_seed(0)
    data = _windows(4, seed=3)
    model = _fitted(TINY, data)
    model.train()
    first, again, other = _sample(model, data, seed=5), _sample(model, data, seed=5), _sample(model, data, seed=6)
    assert torch.equal(first, again)
    assert not torch.allclose(first, other)
    assert model.training


def test_guidance_mixes_the_conditional_and_unconditional_predictions() -> None:
    torch.manual_seed(0)
    data = _windows(4, seed=3)
    # One DDIM step lands on x̂0 of the first noise, so the guided sample is the affine mix exactly.
    model = _fitted(_tiny(sampling_steps=1), data)
    conditional = _sample(model, data, guidance_scale=1.0)
    unconditional = model.sample(data.human, data.robot, data.occupancy, None,
                                 generator=torch.Generator().manual_seed(0))
    assert not torch.allclose(conditional, unconditional)
    for scale in (0.0, 3.5):
        guided = _sample(model, data, guidance_scale=scale)
        torch.testing.assert_close(guided, unconditional + scale * (conditional - unconditional),
                                   atol=1e-4, rtol=1e-4)
    nulls = torch.full_like(data.intention, NULL_CLASS)
    torch.testing.assert_close(_sample(model, dataclasses.replace(data, intention=nulls)), unconditional)
    with pytest.raises(ValueError, match="guidance scale"):
        _sample(model, data, guidance_scale=-1.0)


def test_a_model_without_the_intention_samples_the_same_future_for_every_class() -> None:
    torch.manual_seed(0)
    data = _windows(4, seed=3)
    model = _fitted(_tiny(use_intention=False), data)
    other = dataclasses.replace(data, intention=(data.intention + 1) % CLASSES)
    torch.testing.assert_close(_sample(model, data), _sample(model, other))
    with_intention = _fitted(TINY, data)
    assert not torch.allclose(_sample(with_intention, data), _sample(with_intention, other))


def test_the_model_without_diffusion_regresses_the_future(
        trained_without_diffusion: tuple[MotionDiffusion, list[float]]) -> None:
    model, history = trained_without_diffusion
    assert model.denoiser.future_proj is None and model.denoiser.time_mlp is None
    assert np.mean(history[-20:]) < 0.1 * np.mean(history[:5])
    test = _windows(96, seed=7)
    predicted = model.sample(test.human, test.robot, test.occupancy, test.intention)
    assert float((_nearest_class(predicted, test.robot) == test.intention).float().mean()) >= 0.9
    # No noise: the generator changes nothing.
    torch.testing.assert_close(predicted, _sample(model, test, seed=3))


def test_the_model_without_human_motion_ignores_the_human_frames() -> None:
    torch.manual_seed(0)
    data = _windows(4, seed=3)
    other_human = dataclasses.replace(data, human=torch.randn(4, HISTORY, HUMAN))
    without = _fitted(_tiny(use_human=False), data)
    assert without.denoiser.human_proj is None
    torch.testing.assert_close(_sample(without, data), _sample(without, other_human))
    torch.testing.assert_close(_sample(without, data), _sample(without, dataclasses.replace(data, human=None)))
    with_human = _fitted(TINY, data)
    assert not torch.allclose(_sample(with_human, data), _sample(with_human, other_human))
    with pytest.raises(ValueError, match="use_human"):
        _sample(with_human, dataclasses.replace(data, human=None))


def test_the_model_takes_and_gives_raw_values() -> None:
    torch.manual_seed(0)
    data = _windows(4, seed=3)
    model = _fitted(TINY, data)
    # Moving the robot's joints and the normalisation's robot mean together moves the future by
    # as much: the model reads and writes raw joints, normalised inside.
    shift = torch.tensor([100.0, -50.0, 3.0])
    norm = model.normalisation
    moved = MotionDiffusion(TINY, MotionNormalisation(
        norm.human, Normalisation(norm.robot.mean + shift.numpy(), norm.robot.std)))
    moved.load_state_dict({k: v for k, v in model.state_dict().items() if not k.startswith("robot_mean")},
                          strict=False)
    shifted = dataclasses.replace(data, robot=data.robot + shift)
    torch.testing.assert_close(_sample(moved, shifted), _sample(model, data) + shift, atol=1e-3, rtol=1e-4)
    # A per-frame occupancy that repeats the window's is the same input.
    per_frame = dataclasses.replace(data, occupancy=data.occupancy.unsqueeze(1).expand(-1, HISTORY, -1))
    torch.testing.assert_close(_sample(model, per_frame), _sample(model, data))


def test_the_state_dict_carries_the_weights_and_the_normalisation() -> None:
    torch.manual_seed(0)
    data = _windows(4, seed=3)
    model = _fitted(TINY, data)
    assert {"human_mean", "human_std", "robot_mean", "robot_std"} <= set(model.state_dict())
    assert "alpha_bar" not in model.state_dict()
    torch.manual_seed(1)
    restored = MotionDiffusion(MotionDiffusionConfig.from_dict(json.loads(json.dumps(TINY.to_dict()))))
    restored.load_state_dict(model.state_dict())
    assert restored.normalisation.to_dict() == model.normalisation.to_dict()
    assert torch.equal(_sample(restored, data), _sample(model, data))


def test_the_motion_normalisation_has_a_human_and_a_robot_part() -> None:
    both = MotionNormalisation.fit(torch.randn(3, 4, HUMAN), torch.randn(3, 4, ROBOT))
    document = json.loads(json.dumps(both.to_dict()))
    assert set(document) == {"human", "robot"}  # the committed checkpoints' format
    back = MotionNormalisation.from_dict(document)
    np.testing.assert_array_equal(back.human.mean, both.human.mean)
    np.testing.assert_array_equal(back.robot.std, both.robot.std)
    with pytest.raises(ValueError, match="lacks 'robot'"):
        MotionNormalisation.from_dict({"human": both.human.to_dict()})
    with pytest.raises(ValueError, match="reads 5 and 3"):
        MotionDiffusion(TINY, MotionNormalisation.identity(HUMAN, ROBOT + 1))


def test_the_configuration_round_trips_through_json() -> None:
    config = _tiny(use_human=False, use_diffusion=False, guidance_scale=1.0)
    assert MotionDiffusionConfig.from_dict(json.loads(json.dumps(config.to_dict()))) == config
    assert MotionDiffusionConfig.from_dict({"human_dim": 1, "robot_dim": 2, "occupancy_dim": 0,
                                            "n_classes": 3}) == MotionDiffusionConfig(1, 2, 0, 3)
    with pytest.raises(ValueError, match="unknown fields"):
        MotionDiffusionConfig.from_dict({**config.to_dict(), "n_decoder_layers": 1})
    with pytest.raises(ValueError, match="not a motion diffusion configuration"):
        MotionDiffusionConfig.from_dict({"human_dim": 1})


@pytest.mark.parametrize(("change", "message"), [
    ({"robot_dim": 0}, "robot_dim must be a positive integer"),
    ({"history": 2.5}, "history must be a positive integer"),
    ({"n_layers": True}, "n_layers must be a positive integer"),
    ({"occupancy_dim": -1}, "occupancy_dim must be a non-negative integer"),
    ({"n_heads": 5}, "not divisible by n_heads"),
    ({"dim_model": 33, "n_heads": 3}, "must be even"),
    ({"sampling_steps": 21}, "exceeds diffusion_steps"),
    ({"feedforward_activation": "tanh"}, "feedforward_activation must be one of"),
    ({"class_dropout": 1.0}, r"class_dropout must be in \[0, 1\)"),
    ({"dropout": -0.1}, r"dropout must be in \[0, 1\)"),
    ({"guidance_scale": -1.0}, "guidance_scale must be a non-negative number"),
    ({"guidance_scale": float("nan")}, "guidance_scale must be a non-negative number"),
    ({"velocity_weight": -5.0}, "velocity_weight must be a non-negative number"),
    ({"use_human": 1}, "use_human must be True or False"),
])
def test_a_bad_configuration_value_is_refused_by_name(change: dict[str, Any], message: str) -> None:
    with pytest.raises(ValueError, match=message):
        _tiny(**change)


def test_inputs_of_other_shapes_or_classes_are_refused_by_name() -> None:
    data = _windows(4, seed=3)
    model = _fitted(TINY, data)
    cases: list[tuple[dict[str, Any], str]] = [
        ({"robot": data.robot[:, 1:]}, r"robot must be \(B, 4, 3\)"),
        ({"human": data.human[..., :2] if data.human is not None else None}, r"human must be \(4, 4, 5\)"),
        ({"occupancy": data.occupancy[:, :1]}, "occupancy must be"),
        ({"intention": data.intention.float()}, "intention must be"),
        ({"intention": torch.tensor([0, 1, 2, CLASSES])}, "an intention is a class in"),
        ({"future": data.future[:, :1]}, r"future must be \(4, 3, 3\)"),
    ]
    for change, message in cases:
        with pytest.raises(ValueError, match=message):
            model.loss(dataclasses.replace(data, **change))


def test_zero_velocity_holds_the_last_frame() -> None:
    robot = torch.randn(2, HISTORY, ROBOT)
    held = zero_velocity(robot, HORIZON)
    assert held.shape == (2, HORIZON, ROBOT)
    assert torch.equal(held, robot[:, -1:].repeat(1, HORIZON, 1))


def test_the_paper_configuration_has_the_papers_sizes() -> None:
    config = paper_config(human_dim=55, robot_dim=20, occupancy_dim=6, n_classes=8)
    expected = {"history": 30, "horizon": 10, "dim_model": 256, "n_heads": 8, "n_layers": 4, "dim_feedforward": 256,
                "feedforward_activation": "gelu", "dropout": 0.1, "diffusion_steps": 300, "sampling_steps": 30,
                "guidance_scale": 3.5, "class_dropout": 0.1, "velocity_weight": 5.0, "use_human": True,
                "use_diffusion": True, "use_intention": True}
    assert {k: config.to_dict()[k] for k in expected} == expected
    assert MotionDiffusionConfig(55, 20, 6, 8) == config
    assert cpu_config(55, 20, 6, 8) == dataclasses.replace(config, n_layers=2)
    assert cpu_config(55, 20, 6, 8, n_layers=3).n_layers == 3
    assert paper_config(55, 20, 6, 8, use_diffusion=False).use_diffusion is False
    n_parameters = sum(p.numel() for p in MotionDiffusion(config).parameters())
    assert 1.5e6 < n_parameters < 2.0e6


@pytest.mark.slow
def test_the_cpu_size_samples_ddim_30_with_guidance_within_the_tick_budget_on_one_thread() -> None:
    config = cpu_config(human_dim=55, robot_dim=20, occupancy_dim=6, n_classes=8)
    model = MotionDiffusion(config).eval()
    human, robot, occupancy = torch.randn(1, 30, 55), torch.randn(1, 30, 20), torch.eye(6)[:1]
    intention = torch.tensor([3])
    for _ in range(2):
        model.sample(human, robot, occupancy, intention)
    times = []
    for seed in range(9):
        start = time.perf_counter()
        model.sample(human, robot, occupancy, intention, generator=torch.Generator().manual_seed(seed))
        times.append(time.perf_counter() - start)
    assert statistics.median(times) < 0.25
