"""What the simulation can perform: one record per skill, registered beside its expert.

A :class:`SimSkill` holds everything the simulation needs of one skill, in one place:

- ``expert``: makes the skill's scripted expert (a :class:`~rhino_bt.policies.experts.base.ScriptedExpert`
  subclass for a manipulation, the motion expert for a motion);
- ``success``: the world's verdict that the skill was done (:mod:`rhino_bt.sim.success`), which
  ``eval experts`` judges by and which ends a policy that reports no progress;
- ``human``: the human's part in it, for a skill that needs one (a hand-over): what the human
  holds when the skill starts and the events it plays;
- ``reach``: what the reach stand-in's hand goes toward (an object, ``table`` or ``human``).

Each expert module registers its skills with :func:`register` when it is imported. What an
episode of a skill runs first is not registered: it comes from the scenario's occupancy graph
(:func:`rhino_bt.eval.episode.prerequisites`). A skill of one's own is added the same way,
from any module, without editing rhino-bt::

    from rhino_bt.policies.sim_skills import SimSkill, register

    register(SimSkill("poke_can", PokeCan, success=can_moved, reach="can"))
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any, Protocol

from rhino_bt.policies.base import Policy
from rhino_bt.robots.kinematics import H1Kinematics
from rhino_bt.robots.profile import RobotProfile
from rhino_bt.scenario import IntentionEvent, TakeEvent, TimelineEvent
from rhino_bt.sim.success import SuccessCheck
from rhino_bt.sim.world import World


class ExpertFactory(Protocol):
    """Makes a skill's expert: ``(world, kinematics, profile, skill_name, human) -> Policy``."""

    def __call__(
        self, world: World, kinematics: H1Kinematics, profile: RobotProfile, skill_name: str, human: Any = None
    ) -> Policy: ...


@dataclass(frozen=True)
class HumanPart:
    """How the human takes part in a skill that needs one (a hand-over).

    Args:
        timeline: returns the events the human plays, their times counted from the skill's start.
        holding: what the human holds when the skill starts, object -> hand.
    """

    timeline: Callable[[], list[TimelineEvent]]
    holding: Mapping[str, str] = field(default_factory=lambda: MappingProxyType({}))


def takes(obj: str, within_s: float = 15.0) -> HumanPart:
    """The human's part in a hand-over to the human: it takes ``obj`` once the robot holds it out."""
    return HumanPart(lambda: [TakeEvent(0.0, obj, within_s=within_s)])


def offers(intention: str, obj: str, hand: str, hold_s: float = 6.0) -> HumanPart:
    """The human's part in a hand-over to the robot: it holds ``obj`` in ``hand`` from the start
    and shows ``intention`` (holding it out) for ``hold_s``."""
    return HumanPart(lambda: [IntentionEvent(0.0, intention, hold_s=hold_s)], MappingProxyType({obj: hand}))


@dataclass(frozen=True)
class SimSkill:
    """One skill as the simulation performs it (module docstring).

    Args:
        name: the skill's name in the scenarios.
        expert: makes its scripted expert.
        success: the world's check that it was done.
        human: the human's part, or None.
        reach: what the reach stand-in goes toward (``table`` when not said).
        motion: an expressive motion (mirrors the human; ends when the human stops).
    """

    name: str
    expert: ExpertFactory
    success: SuccessCheck
    human: HumanPart | None = None
    reach: str = "table"
    motion: bool = False


_SKILLS: dict[str, SimSkill] = {}
SKILLS: Mapping[str, SimSkill] = MappingProxyType(_SKILLS)
"""Every registered skill, by name (read-only: add with :func:`register`)."""


def register(skill: SimSkill, *, replace: bool = False) -> SimSkill:
    """Add ``skill`` to :data:`SKILLS`.

    Args:
        skill: the record.
        replace: allow replacing a registered skill of the same name.

    Returns:
        The record (so a module can keep it).

    Raises:
        ValueError: when a skill of that name is registered already and ``replace`` is False.
    """
    if skill.name in _SKILLS and not replace and _SKILLS[skill.name] != skill:
        raise ValueError(f"a simulated skill {skill.name!r} is registered already; pass replace=True to replace it")
    _SKILLS[skill.name] = skill
    return skill


def register_all(*skills: SimSkill) -> tuple[SimSkill, ...]:
    """:func:`register` each of ``skills``; returns them (a module's ``SKILLS``)."""
    return tuple(register(skill) for skill in skills)


def unregister(name: str) -> None:
    """Remove a registered skill (a test's toy skill, when the test is done).

    Raises:
        KeyError: when no skill of that name is registered.
    """
    del _SKILLS[name]


def manipulation_experts() -> list[str]:
    """The names of the registered manipulation skills, in registration order."""
    return [name for name, skill in _SKILLS.items() if not skill.motion]


def motion_experts() -> list[str]:
    """The names of the registered motions, in registration order."""
    return [name for name, skill in _SKILLS.items() if skill.motion]
