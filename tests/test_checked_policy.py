"""A policy without progress ends by the world's success check (SuccessCheckedPolicy)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from rhino_bt.dsl import load_scenario
from rhino_bt.eval.checked import SuccessCheckedPolicy
from rhino_bt.policies.base import PolicyInput, PolicyOutput
from rhino_bt.robots.h1 import H1
from rhino_bt.scenario import Skill
from rhino_bt.signals import Observation, RobotState
from rhino_bt.sim.world import build_world

OFFICE = Path(__file__).resolve().parent.parent / "scenarios" / "office.yaml"


class Holder:
    """Holds the start pose and never says how far it is."""

    def __init__(self, progress: float | None = None) -> None:
        self.progress = progress
        self.pose = np.zeros(H1.n_joints)

    def reset(self, skill: Skill, observation: Observation, start_pose: np.ndarray) -> None:
        self.pose = start_pose.copy()

    def step(self, inputs: PolicyInput) -> PolicyOutput:
        return PolicyOutput(self.pose, self.progress)


def _inputs(q: np.ndarray, t: float) -> PolicyInput:
    observation = Observation(t, RobotState(q, np.zeros_like(q)), None)
    return PolicyInput(observation, t, {})


def test_progress_comes_from_the_success_check_when_the_policy_has_none() -> None:
    office = load_scenario(OFFICE)
    world = build_world("office", seed=0)
    q = H1.idle_pose({})
    policy = SuccessCheckedPolicy(Holder(), world)
    policy.reset(office.skills["toggle_lamp"], Observation(0.0, RobotState(q, np.zeros_like(q)), None), q)
    assert policy.step(_inputs(q, 0.5)).progress == 0.0  # the lamp has not toggled yet
    world.set_lamp(not world.lamp_on)
    out = policy.step(_inputs(q, 1.0))
    assert out.progress == 1.0  # toggled since the skill started: done
    assert np.array_equal(out.q, q)  # the command is the inner policy's


def test_a_policy_with_progress_is_passed_through() -> None:
    office = load_scenario(OFFICE)
    world = build_world("office", seed=0)
    q = H1.idle_pose({})
    policy = SuccessCheckedPolicy(Holder(progress=0.3), world)
    policy.reset(office.skills["toggle_lamp"], Observation(0.0, RobotState(q, np.zeros_like(q)), None), q)
    world.set_lamp(not world.lamp_on)
    assert policy.step(_inputs(q, 1.0)).progress == 0.3
