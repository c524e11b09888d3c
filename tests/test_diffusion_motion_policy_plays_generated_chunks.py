"""The diffusion motion policy in the loop: the skill starts with the start pose queued, generations
run off the tick thread about every 10 ticks (3 Hz), each chunk continues from the end of the queue
so the targets never jump, a late generation is awaited in lockstep and held through otherwise
(the tick never waits), a single-arm motion drives only its arm and hand, a failed or non-finite
generation fails the skill, the scenario's motion skills build it from their checkpoint, and
``tick --sim --motions learned`` plays a motion by it."""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np
import pytest
import torch

from rhino_bt.cli import main
from rhino_bt.dsl import load_scenario
from rhino_bt.errors import ScenarioError
from rhino_bt.eval.episode import gesture_shown, prepare_start, run_skill, start_motion, start_skill
from rhino_bt.eval.rig import build_rig
from rhino_bt.policies.base import Policy, PolicyFailure, PolicyInput, PolicyOutput
from rhino_bt.policies.diffusion import MotionDiffusion, MotionNormalisation, cpu_config
from rhino_bt.policies.diffusion.policy import LEAD_FRAMES, DiffusionMotionPolicy
from rhino_bt.policies.diffusion.storage import (
    LoadedMotionModel,
    MotionInputs,
    human_dim,
    motion_inputs,
    save_motion_model,
)
from rhino_bt.policies.experts.motions import ClearedMotion
from rhino_bt.policies.learned import LearnedPolicies
from rhino_bt.policies.standin import DryPolicies, ForcedOutcomes
from rhino_bt.robots.h1 import H1
from rhino_bt.scenario import Scenario, Skill
from rhino_bt.signals import Observation, RobotState

torch.set_num_threads(1)

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"
STEP = 0.01
"""The ramp model's per-frame step (rad)."""


class _Ramp(MotionDiffusion):
    """A stand-in model for the playback's logic: every future frame is the last history frame plus
    ``STEP`` per frame, after ``delay_s`` (a slow generation) or raising ``fail``."""

    delay_s = 0.0
    fail: Exception | None = None
    value = 1.0

    def sample(self, human: torch.Tensor | None, robot: torch.Tensor, occupancy: torch.Tensor,
               intention: torch.Tensor | None, generator: torch.Generator | None = None,
               guidance_scale: float | None = None) -> torch.Tensor:
        time.sleep(self.delay_s)
        if self.fail is not None:
            raise self.fail
        steps = torch.arange(1, self.config.horizon + 1, dtype=robot.dtype)[None, :, None]
        return (robot[:, -1:] + self.value * STEP * steps).to(torch.float32)


class _Slow(MotionDiffusion):
    """The real model, 150 ms late (a busy machine)."""

    def sample(self, *args: object, **kwargs: object) -> torch.Tensor:
        time.sleep(0.15)
        return super().sample(*args, **kwargs)  # type: ignore[arg-type]


def _dining() -> Scenario:
    return load_scenario(SCENARIOS / "dining.yaml")


def _loaded(scenario: Scenario, model_class: type[MotionDiffusion] = _Ramp, **config: int) -> LoadedMotionModel:
    inputs = motion_inputs(scenario, H1)
    c = cpu_config(human_dim(inputs.occupancy_dim), len(inputs.joints), inputs.occupancy_dim, len(inputs.classes),
                   dim_model=32, n_heads=4, n_layers=1, dim_feedforward=32, sampling_steps=3, **config)
    model = model_class(c)
    return LoadedMotionModel(model, c, model.normalisation, inputs, {}, Path("ramp.safetensors"))


def _observation(t: float) -> Observation:
    return Observation(t, RobotState(np.zeros(H1.n_joints), np.zeros(H1.n_joints)), None)


def _run(policy: DiffusionMotionPolicy, scenario: Scenario, ticks: int, start: np.ndarray) -> list[np.ndarray]:
    skill = scenario.skills["thumb_up"]
    policy.reset(skill, _observation(0.0), start)
    occupancy = dict(scenario.initial)
    return [policy.step(PolicyInput(_observation(k / 30), k / 30, occupancy)).q for k in range(ticks)]


def test_the_start_pose_plays_first_then_the_chunks_continue_without_a_jump() -> None:
    scenario = _dining()
    policy = DiffusionMotionPolicy(_loaded(scenario), H1, scenario.skills["thumb_up"], "thumbup", lockstep=True)
    start = np.linspace(-0.2, 0.2, H1.n_joints)
    targets = np.stack(_run(policy, scenario, 60, start))
    driven = policy.columns
    assert np.allclose(targets[:LEAD_FRAMES], start)  # the reaction time: the start pose queued
    steps = np.diff(targets[LEAD_FRAMES - 1:, driven], axis=0)
    assert np.allclose(steps, STEP, atol=1e-5)  # every chunk continues exactly from the queue's end
    assert policy.generations == 6  # one every 10 ticks: 3 Hz


def test_a_single_arm_motion_moves_only_its_arm_and_hand() -> None:
    scenario = _dining()
    wave = scenario.skills["wave"]
    policy = DiffusionMotionPolicy(_loaded(scenario), H1, wave, "waving", lockstep=True)
    start = np.zeros(H1.n_joints)
    policy.reset(wave, _observation(0.0), start)
    q = [policy.step(PolicyInput(_observation(k / 30), k / 30, dict(scenario.initial))).q for k in range(30)][-1]
    right = H1.group_mask(("right_arm", "right_hand"))
    assert np.all(q[right] > 0.1)  # the right arm and hand follow the generated frames
    assert np.all(q[~right] == 0.0)  # the left arm, the left hand and the head hold the start pose


@pytest.mark.parametrize("delay_s", [0.2, 0.45])
def test_without_lockstep_a_late_generation_is_held_through_and_the_tick_never_waits(delay_s: float) -> None:
    scenario = _dining()
    loaded = _loaded(scenario)
    loaded.model.delay_s = delay_s  # type: ignore[attr-defined]
    policy = DiffusionMotionPolicy(loaded, H1, scenario.skills["thumb_up"], "thumbup", lockstep=False)
    skill = scenario.skills["thumb_up"]
    policy.reset(skill, _observation(0.0), np.zeros(H1.n_joints))
    occupancy = dict(scenario.initial)
    worst, targets = 0.0, []
    for k in range(30):
        begin = time.perf_counter()
        targets.append(policy.step(PolicyInput(_observation(k / 30), k / 30, occupancy)).q)
        worst = max(worst, time.perf_counter() - begin)
        time.sleep(max(0.0, 1 / 30 - (time.perf_counter() - begin)))
    assert worst < 0.05  # a slow generation never holds a tick up
    if delay_s * 30 < LEAD_FRAMES - 1:
        assert policy.waited == 0  # 200 ms: within the queue's lead, nothing held
    else:
        assert policy.waited > 0  # 450 ms: the queue ran dry, the last target held
    jumps = np.abs(np.diff(np.stack(targets)[:, policy.columns], axis=0))
    assert jumps.max() <= STEP + 1e-5  # holding, then going on from where it held


def test_in_lockstep_the_same_seed_gives_the_same_motion_however_slow_the_generation() -> None:
    scenario = _dining()
    fast = _loaded(scenario, MotionDiffusion)
    slow_model = _Slow(fast.config)
    slow_model.load_state_dict(fast.model.state_dict())
    start = np.zeros(H1.n_joints)
    runs = []
    for model in (fast.model, slow_model):
        loaded = LoadedMotionModel(model, fast.config, fast.normalisation, fast.inputs, {}, fast.path)
        policy = DiffusionMotionPolicy(loaded, H1, scenario.skills["thumb_up"], "thumbup", lockstep=True, seed=7)
        runs.append(np.stack(_run(policy, scenario, 25, start)))
    assert np.array_equal(runs[0], runs[1])  # the slow one was awaited where it was needed
    assert not np.allclose(runs[0][-1], start)  # the (untrained) model did move the arms


@pytest.mark.parametrize("fault", ["raises", "not finite"])
def test_a_failed_generation_fails_the_skill(fault: str) -> None:
    scenario = _dining()
    loaded = _loaded(scenario)
    if fault == "raises":
        loaded.model.fail = RuntimeError("out of memory")  # type: ignore[attr-defined]
    else:
        loaded.model.value = float("nan")  # type: ignore[attr-defined]
    policy = DiffusionMotionPolicy(loaded, H1, scenario.skills["thumb_up"], "thumbup", lockstep=True)
    with pytest.raises(PolicyFailure, match="generation"):
        _run(policy, scenario, 10, np.zeros(H1.n_joints))


def _scenario_with_motion_model(tmp_path: Path, inputs: MotionInputs | None = None) -> Scenario:
    """dining.yaml with its motions' checkpoint a small untrained model in tmp_path."""
    scenario = _dining()
    folder = tmp_path / "scenarios"
    folder.mkdir()
    text = (SCENARIOS / "dining.yaml").read_text().replace("../models/checkpoints/dining/motion.safetensors",
                                                         str(tmp_path / "motion.safetensors"))
    (folder / "dining.yaml").write_text(text)
    real = inputs or motion_inputs(scenario, H1)
    c = cpu_config(human_dim(real.occupancy_dim), len(real.joints), real.occupancy_dim, len(real.classes),
                   dim_model=32, n_heads=4, n_layers=1, dim_feedforward=32)
    model = MotionDiffusion(c, MotionNormalisation.identity(c.human_dim, c.robot_dim))
    save_motion_model(tmp_path / "motion.safetensors", model, c, model.normalisation, {}, real)
    return load_scenario(folder / "dining.yaml")


def test_the_scenarios_motion_skills_build_the_diffusion_policy_from_their_checkpoint(tmp_path: Path) -> None:
    scenario = _scenario_with_motion_model(tmp_path)
    motions = [n for n, s in scenario.skills.items() if s.policy.type == "diffusion"]
    factory = LearnedPolicies(scenario, H1, DryPolicies(H1, ForcedOutcomes(())), only=motions, lockstep=True)
    assert factory.views() == ()  # the motion model reads no camera
    built = {n: factory.policy_for(scenario.skills[n]) for n in motions}
    assert all(isinstance(p, DiffusionMotionPolicy) for p in built.values())
    assert len({id(p.loaded) for p in built.values()}) == 1  # one file, read once
    assert {n: k for n, k in factory.kinds().items() if k == "diffusion"} == dict.fromkeys(motions, "diffusion")
    assert factory.policy_for(scenario.skills["pick_can"]).__class__.__name__ != "ACTSkillPolicy"  # not in only


def test_a_motion_model_of_other_classes_is_an_error_at_the_checkpoint_line(tmp_path: Path) -> None:
    real = motion_inputs(_dining(), H1)
    other = MotionInputs(real.scenario, tuple(f"class_{i}" for i in range(len(real.classes))), real.joints,
                         real.occupancy_variables, real.occupancy_values)
    scenario = _scenario_with_motion_model(tmp_path, other)
    factory = LearnedPolicies(scenario, H1, DryPolicies(H1, ForcedOutcomes(())), only=["wave"], lockstep=True)
    with pytest.raises(ScenarioError) as caught:
        factory.policy_for(scenario.skills["wave"])
    text = str(caught.value)
    line = next(n for n, t in enumerate((tmp_path / "scenarios" / "dining.yaml").read_text().splitlines(), 1)
                if "motion.safetensors" in t and n > 170)
    assert "waving" in text and "rhino-bt train motions" in text and f"dining.yaml:{line}" in text


def test_a_missing_motion_model_is_an_error_before_the_run(tmp_path: Path) -> None:
    scenario = _scenario_with_motion_model(tmp_path)
    (tmp_path / "motion.safetensors").unlink()
    factory = LearnedPolicies(scenario, H1, DryPolicies(H1, ForcedOutcomes(())), only=["wave", "cheers"])
    with pytest.raises(ScenarioError) as caught:
        factory.views()
    assert str(caught.value).count("does not exist") == 2  # both skills' lines, at once


def test_tick_sim_with_learned_motions_plays_the_wave_from_the_model(tmp_path: Path) -> None:
    _scenario_with_motion_model(tmp_path)
    script = tmp_path / "scenarios" / "wave.yaml"
    script.write_text("scenario: dining.yaml\nduration_s: 5\ntimeline:\n  - {t: 0.5, intention: waving, hold_s: 3.0}\n")
    log = tmp_path / "run.jsonl"
    assert main(["tick", str(script), "--sim", "--motions", "learned", "--intention", "oracle", "--log", str(log),
                 "--quiet"]) == 0
    rows = [json.loads(line) for line in log.read_text().splitlines()]
    waving = [r for r in rows if r["skill"] == "wave"]
    assert len(waving) > 60  # the motion ran while the person waved
    model = [i for i, r in enumerate(waving) if r["phase"] in ("generating", "playing")]
    assert len(model) > 30 and model == list(range(model[0], len(waving)))  # by the diffusion policy to the end
    assert "wave" not in {r["phase"] for r in waving}  # before it only the clearing moves, not the expert's wave
    assert all(r["progress"] is None for r in waving)  # a motion ends by the rules, not by progress


@pytest.mark.parametrize("name", ["dining", "office"])
def test_each_scenario_ships_the_motion_model_its_motion_skills_name(name: str) -> None:
    scenario = load_scenario(SCENARIOS / f"{name}.yaml")
    motions = [n for n, s in scenario.skills.items() if s.policy.type == "diffusion"]
    factory = LearnedPolicies(scenario, H1, DryPolicies(H1, ForcedOutcomes(())), only=motions, lockstep=True)
    assert factory.views() == ()  # every checkpoint line checked: the file exists and fits the scenario
    built = {n: factory.policy_for(scenario.skills[n]) for n in motions}
    assert motions and all(isinstance(p, DiffusionMotionPolicy) for p in built.values())
    assert all(p.loaded.training.get("history") for p in built.values())  # trained, not a fresh model


class _Phases:
    """A policy's phases, tick by tick."""

    def __init__(self, inner: Policy) -> None:
        self.inner = inner
        self.phases: list[str | None] = []

    def reset(self, skill: Skill, observation: Observation, start_pose: np.ndarray) -> None:
        self.inner.reset(skill, observation, start_pose)

    def step(self, inputs: PolicyInput) -> PolicyOutput:
        out = self.inner.step(inputs)
        self.phases.append(out.phase)
        return out


def test_in_the_simulation_a_generated_motion_first_takes_the_hand_off_the_table() -> None:
    scenario = load_scenario(SCENARIOS / "office.yaml")
    rig = build_rig(scenario, layout=0, person=50, perturb=0, holding={})
    assert prepare_start(rig, "place_stamp")
    start_skill(rig, "place_stamp")
    assert run_skill(rig, "place_stamp").success  # the right hand ends over the table, beside the hat rack
    cap = rig.world.object_pos("cap").copy()
    prepared, gesture = start_motion(rig, "wave", 3.0)
    policy = rig.policies("experts", motions="learned").policy_for(scenario.skills["wave"])
    assert prepared and isinstance(policy, ClearedMotion) and isinstance(policy.motion, DiffusionMotionPolicy)
    watched = _Phases(policy)
    run_skill(rig, "wave", policy=watched, source=gesture_shown(scenario, gesture, 3.0))
    generated = [i for i, p in enumerate(watched.phases) if p in ("generating", "playing")]
    assert generated and generated[0] > 0  # the clearing moves came first
    assert all(p not in ("generating", "playing") for p in watched.phases[:generated[0]])
    assert "up_right" in watched.phases[:generated[0]]  # the hand over the table went up before the model moved it
    assert np.linalg.norm(rig.world.object_pos("cap") - cap) < 0.01  # the cap stays on its rack
