"""LearnedPolicies: the scenario's own policies, built from each skill's ``policy:`` entry.

- ``type: act``: the skill's trained ACT (:class:`~rhino_bt.policies.act.policy.ACTSkillPolicy`),
  loaded from the checkpoint the entry names, relative to the scenario file. The tree's
  compiler checks every such file before it builds a node (:class:`LoadsCheckpoints`: a
  missing or corrupt file is an error at its ``checkpoint:`` line); a file that reads but does
  not hold that skill's policy is an error at the same line when the policy is built.
- Every other type (the motions' ``diffusion`` until their model exists, idle, scripted) is the
  *fallback* factory's: in the simulation the scripted experts. Which skills are learned and
  which fall back, :meth:`LearnedPolicies.kinds` says, and the run's summary prints it.
- The return to a start pose (rule 6) is the fallback's.
- :meth:`LearnedPolicies.views` are the camera views the learned policies read: the backend
  renders (or its camera adapter cuts) exactly those.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from rhino_bt.checkpoint import CheckpointError
from rhino_bt.errors import Diagnostic, ScenarioError
from rhino_bt.policies.act.policy import ACTSkillPolicy, joint_indices
from rhino_bt.policies.act.storage import LoadedACT, load_act
from rhino_bt.policies.base import Policy, PolicyFactory, ReturnPolicy, checkpoint_path, verify_checkpoints
from rhino_bt.robots.profile import RobotProfile
from rhino_bt.scenario import Scenario, Skill
from rhino_bt.signals import CameraSpec

LEARNED_TYPES: frozenset[str] = frozenset({"act"})
"""The policy types this factory builds from checkpoints (the others fall back)."""


class LearnedPolicies:
    """The scenario's learned policies, the fallback's for the rest (module docstring).

    Args:
        scenario: the scenario (its skills' ``policy:`` entries, its file for relative paths).
        profile: the robot profile.
        fallback: the factory of every skill without a learned policy type.
        only: the skills to run learned (the others fall back, learned type or not); None: every
            skill whose type is learned.

    Raises:
        rhino_bt.errors.ScenarioError: at the skill's ``checkpoint:`` line, for a file that does
            not hold that skill's policy for this robot.
    """

    checkpoint_types: frozenset[str] = LEARNED_TYPES

    def __init__(self, scenario: Scenario, profile: RobotProfile, fallback: PolicyFactory,
                 only: Sequence[str] | None = None) -> None:
        self.scenario = scenario
        self.profile = profile
        self.fallback = fallback
        self.only = None if only is None else frozenset(only)
        self._loaded: dict[str, LoadedACT] = {}

    def learned(self, skill: Skill) -> bool:
        """Whether ``skill`` runs a learned policy of this factory."""
        return skill.policy.type in LEARNED_TYPES and (self.only is None or skill.name in self.only)

    def kinds(self) -> dict[str, str]:
        """skill -> ``act`` or ``fallback``, for every skill of the scenario."""
        return {name: (s.policy.type if self.learned(s) else "fallback") for name, s in self.scenario.skills.items()}

    def load(self, skill: Skill) -> LoadedACT:
        """The skill's checkpoint, read once.

        Raises:
            rhino_bt.errors.ScenarioError: at its ``checkpoint:`` line, when the file cannot be
                used for the skill.
        """
        if skill.name not in self._loaded:
            path = checkpoint_path(self.scenario, skill)
            mark = skill.marks.get("policy.checkpoint", skill.policy.mark)
            try:
                if path is None:
                    raise CheckpointError(f"the {skill.policy.type} policy of skill '{skill.name}' names no checkpoint")
                loaded = load_act(Path(path), skill=skill.name)
                joint_indices(loaded, self.profile)  # the joints fit this robot
            except (CheckpointError, ValueError) as exc:
                raise ScenarioError([Diagnostic(mark, str(exc), "train it: rhino-bt train skills --scenario "
                                                f"{Path(self.scenario.source).name} --skill {skill.name}")]) from exc
            self._loaded[skill.name] = loaded
        return self._loaded[skill.name]

    def views(self) -> tuple[CameraSpec, ...]:
        """The camera views the scenario's learned policies read (each once, by name).

        Raises:
            rhino_bt.errors.ScenarioError: every missing or corrupt checkpoint, each at its line.
        """
        if self.only is None:
            verify_checkpoints(self.scenario, LEARNED_TYPES)
        out: dict[str, CameraSpec] = {}
        for skill in self.scenario.skills.values():
            if self.learned(skill):
                for view in self.load(skill).views:
                    out.setdefault(view.name, view)
        return tuple(out.values())

    def policy_for(self, skill: Skill) -> Policy:
        """The skill's learned policy, or the fallback's."""
        if not self.learned(skill):
            return self.fallback.policy_for(skill)
        return ACTSkillPolicy(self.load(skill), self.profile)

    def return_policy(self, skill: Skill) -> ReturnPolicy:
        """The fallback's return to the start pose."""
        return self.fallback.return_policy(skill)
