"""Scenario -> py_trees tree: the only place that knows the tree's shape (docs/semantics.md).

The compiled tree reads like the scenario: one branch per intention case, showing which
intention leads to which skill through which guard, resolver and interrupt::

    SafetyGuard "dining"                                  parallel root
    ├── SafetySupervisor                                  every tick
    └── Sequence "task"
        ├── AcceptIntention                               rules 1-5
        └── IntentionSelector "react"                     the branch whose guard holds
            ├── Sequence "pointing_can -> pick_can"
            │   ├── IntentionGuard "pointing_can"
            │   └── OccupancyResolver "pick_can needs [any, empty]"
            │       └── ReverseSkillInterrupt "undo: place_can"
            │           ├── SkillLeaf "pick_can"
            │           └── SkillLeaf "place_can (reverse)"
            ├── Sequence "washing -> brush_with_sponge"
            │   ├── IntentionGuard "washing"
            │   └── OccupancyResolver "brush_with_sponge needs [plate, sponge]"
            │       ├── ...  one child per possible prerequisite
            │       └── SkillLeaf "brush_with_sponge"
            └── Sequence "nobody -> idle"
                ├── IdleGuard "no intention owns the robot"
                └── SkillLeaf "idle"

Cancel intentions have no branch: accepting one leaves no owner, and idle runs (``rhino-bt
render`` draws a note on AcceptIntention that says so).
Each compiled tree has its own blackboard namespace; :class:`CompiledTree` is the runtime's
handle on it (write a tick's inputs, tick, read the command).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import py_trees

from rhino_bt.intent.debouncer import IntentReading
from rhino_bt.nodes import blackboard
from rhino_bt.nodes.accept import AcceptIntention
from rhino_bt.nodes.composites import Sequence
from rhino_bt.nodes.guard import IdleGuard, IntentionGuard
from rhino_bt.nodes.interrupt import ReverseSkillInterrupt
from rhino_bt.nodes.planner import PlannerState, Role
from rhino_bt.nodes.resolver import OccupancyResolver, SkillNode
from rhino_bt.nodes.safety import KeyPoints, SafetyGuard, SafetyReport, SafetySupervisor
from rhino_bt.nodes.selector import IntentionSelector
from rhino_bt.nodes.skill import SkillLeaf
from rhino_bt.occupancy import OccupancyGraph
from rhino_bt.policies.base import LoadsCheckpoints, Policy, PolicyFactory, ReturnPolicy, verify_checkpoints
from rhino_bt.scenario import HANDS, IDLE, Condition, OnInterrupt, Scenario, Skill, SuccessSpec
from rhino_bt.signals import Command, Observation

RETURN_SUCCESS = SuccessSpec(threshold=0.999, warmup_s=0.0)
"""Return-to-start ends when the saved pose is reached, with no warm-up."""


def describe_condition(scenario: Scenario, condition: Condition) -> str:
    """A condition in the paper's notation: ``[any, empty]`` plus world values (``lamp=on``)."""
    hands = ", ".join(condition.get(hand, "any") for hand in HANDS if hand in scenario.hands)
    world = [f"{name}={condition[name]}" for name in scenario.state if name in condition]
    return f"[{hands}]" + (" " + " ".join(world) if world else "")


def case_label(intention: str, when: Condition) -> str:
    """``pointing_table[right: can]`` for a case with a ``when``, else the intention's name."""
    if not when:
        return intention
    return intention + "[" + ", ".join(f"{k}: {v}" for k, v in when.items()) + "]"


class BehaviourTree(py_trees.trees.BehaviourTree):
    """py_trees' tree manager over a compiled root: visitors, tick handlers, snapshots, displays.

    - Ticks as py_trees' own ``BehaviourTree.tick`` does: pre-tick handlers, each visitor's
      ``initialise``, the root's tick with every ticked node shown to the visitors, the full
      visitors over the whole tree, ``finalise``, post-tick handlers, ``count``.
    - The walk over the whole tree is skipped when no visitor is a full one: at 30 Hz next to
      a controller there is no tick to spend on a walk nobody reads.
    """

    def tick(
        self,
        pre_tick_handler: Callable[[py_trees.trees.BehaviourTree], None] | None = None,
        post_tick_handler: Callable[[py_trees.trees.BehaviourTree], None] | None = None,
    ) -> None:
        """One tick of the root (see the class docstring)."""
        if pre_tick_handler is not None:
            pre_tick_handler(self)
        for handler in self.pre_tick_handlers:
            handler(self)
        visitors = self.visitors
        if not visitors:  # the 30 Hz case: nothing to show the nodes to
            for _ in self.root.tick():
                pass
        else:
            for visitor in visitors:
                visitor.initialise()
            ticked = [visitor for visitor in visitors if not visitor.full]
            for node in self.root.tick():
                for visitor in ticked:
                    node.visit(visitor)
            full = [visitor for visitor in visitors if visitor.full]
            if full:
                for node in self.root.iterate():
                    for visitor in full:
                        node.visit(visitor)
            for visitor in visitors:
                visitor.finalise()
        for handler in self.post_tick_handlers:
            handler(self)
        if post_tick_handler is not None:
            post_tick_handler(self)
        self.count += 1


@dataclass
class CompiledTree:
    """A compiled scenario: the py_trees root and the runtime's handle on its blackboard.

    Args:
        scenario: the scenario it was compiled from.
        root: the SafetyGuard root.
        namespace: the tree's own blackboard namespace.
        planner: the shared planner state.
    """

    scenario: Scenario
    root: SafetyGuard
    namespace: str
    planner: PlannerState

    def __post_init__(self) -> None:
        self.tree = BehaviourTree(self.root)
        """py_trees' manager of the root: add visitors (``SnapshotVisitor``) and handlers here."""
        self._io = blackboard.Ports(
            "runtime",
            self.namespace,
            write=(blackboard.OBSERVATION, blackboard.INTENT, blackboard.CLOCK, blackboard.COMMAND),
            read=(blackboard.SAFETY,),
        )

    def tick(self, clock: blackboard.TickClock, observation: Observation, reading: IntentReading) -> Command | None:
        """Tick the tree once with this tick's inputs.

        Args:
            clock: the tick's number, time and period.
            observation: the backend's reading.
            reading: the debouncer's output.

        Returns:
            The command the tree produced, or None when no node wrote one.
        """
        io = self._io
        io.clock.set(clock)
        io.observation.set(observation)
        io.intent.set(reading)
        io.command.set(None)
        self.tree.tick()
        command: Command | None = io.command.get()
        return command

    @property
    def safety(self) -> SafetyReport:
        """The supervisor's latest report."""
        report: SafetyReport = self._io.safety.get()
        return report

    @property
    def paused(self) -> bool:
        """Whether the task tree was paused by the safety guard on the last tick."""
        return self.root.paused


class _OnePolicy:
    """The factory of a tree with one skill: its policy, and no undo."""

    def __init__(self, policy: Policy) -> None:
        self.policy = policy

    def policy_for(self, skill: Skill) -> Policy:
        return self.policy

    def return_policy(self, skill: Skill) -> ReturnPolicy:
        raise AssertionError(f"a tree of one skill has no undo ({skill.name})")


class _Builder:
    def __init__(self, scenario: Scenario, policies: PolicyFactory, namespace: str) -> None:
        self.scenario = scenario
        self.policies = policies
        self.namespace = namespace
        self.graph = OccupancyGraph(scenario)
        self._policy_cache: dict[str, Policy] = {}

    def policy(self, skill: Skill) -> Policy:
        if skill.name not in self._policy_cache:
            self._policy_cache[skill.name] = self.policies.policy_for(skill)
        return self._policy_cache[skill.name]

    def skill_node(self, skill: Skill) -> SkillNode:
        """A skill's leaf, wrapped in its interrupt decorator when rule 6 needs one."""
        leaf = SkillLeaf(skill, self.policy(skill), self.namespace)
        if not skill.is_manipulation or skill.on_interrupt in (OnInterrupt.FINISH, OnInterrupt.NONE):
            return leaf
        if skill.on_interrupt is OnInterrupt.REVERSE and skill.reverse is not None:
            reverse = self.scenario.skills[skill.reverse]
            undo = SkillLeaf(
                reverse, self.policy(reverse), self.namespace, role=Role.REVERSE,
                label=f"{reverse.name} (reverse)",
            )
            label = f"undo: {reverse.name}"
            returns = None
        else:
            returns = self.policies.return_policy(skill)
            undo = SkillLeaf(
                skill, returns, self.namespace,
                role=Role.RETURN_TO_START, success=RETURN_SUCCESS, label=f"{skill.name}: return to start",
            )
            label = "undo: return to start"
        return ReverseSkillInterrupt(leaf, undo, label, self.namespace, returns)

    def prerequisites(self, target: Skill) -> list[Skill]:
        """Every skill that some plan for ``target`` may insert, in declaration order."""
        used: set[str] = set()
        for state in self.graph.graph.nodes:
            steps = self.graph.plan(state, target.precondition)
            if steps:
                used.update(steps)
        return [s for s in self.scenario.skills.values() if s.name in used and s.name != target.name]

    def branch(self, intention: str, case: int) -> py_trees.behaviour.Behaviour:
        spec = self.scenario.intentions[intention].cases[case]
        assert spec.skill is not None
        target = self.scenario.skills[spec.skill]
        label = case_label(intention, spec.when)
        children = [self.skill_node(s) for s in self.prerequisites(target)]
        children.append(self.skill_node(target))
        resolver = OccupancyResolver(
            target, intention, case, children,
            f"{target.name} needs {describe_condition(self.scenario, target.precondition)}",
            self.namespace,
        )
        guard = IntentionGuard(intention, case, label, self.namespace)
        return Sequence(f"{label} -> {target.name}", [guard, resolver])

    def build(self, key_points: KeyPoints | None) -> CompiledTree:
        branches: dict[tuple[str, int], py_trees.behaviour.Behaviour] = {}
        for name, intention in self.scenario.intentions.items():
            for index, case in enumerate(intention.cases):
                if case.cancel or case.skill is None or case.skill == IDLE:
                    continue
                branches[(name, index)] = self.branch(name, index)
        idle_skill = self.scenario.skills[IDLE]
        idle = SkillLeaf(idle_skill, self.policy(idle_skill), self.namespace, role=Role.IDLE)
        idle_branch = Sequence("nobody -> idle", [IdleGuard(self.namespace), idle])
        react = IntentionSelector(branches, idle_branch, "react", self.namespace)
        return self.guarded(react, key_points)

    def guarded(self, react: py_trees.behaviour.Behaviour, key_points: KeyPoints | None) -> CompiledTree:
        """The safety guard over the task: acceptance of intentions, then ``react``."""
        task = Sequence("task", [AcceptIntention(self.namespace), react])
        supervisor = SafetySupervisor(self.scenario.safety, self.namespace, key_points)
        root = SafetyGuard(supervisor, task, self.scenario.id, self.namespace)
        planner = PlannerState(self.scenario, self.graph)
        writer = blackboard.client("compile", self.namespace, write=(blackboard.PLANNER,))
        writer.planner = planner
        writer.unregister(clear=False)  # the planner stays; the one-off writer goes
        return CompiledTree(self.scenario, root, self.namespace, planner)


def compile_tree(
    scenario: Scenario, policies: PolicyFactory, *, key_points: KeyPoints | None = None
) -> CompiledTree:
    """Compile a validated scenario into a py_trees tree with its own blackboard namespace.

    Args:
        scenario: the scenario (from :func:`rhino_bt.dsl.load_scenario`).
        policies: makes each skill's policy (``--dry``: the timed stand-ins).
        key_points: the robot kinematics for the safety supervisor; None takes the key
            points the backend reports.

    Returns:
        The compiled tree.

    Raises:
        ScenarioError: when ``policies`` loads checkpoints (:class:`LoadsCheckpoints`) and one
            of them is missing or corrupt, naming the scenario's ``checkpoint:`` line.
    """
    if isinstance(policies, LoadsCheckpoints):
        verify_checkpoints(scenario, policies.checkpoint_types)
    namespace = blackboard.new_namespace(scenario.id)
    return _Builder(scenario, policies, namespace).build(key_points)


def compile_skill_tree(
    scenario: Scenario, skill: str, policy: Policy, *, key_points: KeyPoints | None = None
) -> CompiledTree:
    """The tree of one skill alone, under the same safety guard: the episodes of one skill.

    - The root is :func:`compile_tree`'s: the safety guard, its supervisor and the acceptance of
      intentions.
    - The task is the skill's own leaf in the role of the plan's target: it starts on the first
      tick, whatever the occupancy, and its run (result, progress) is the planner's last run.
    - No intention branches, no plan, no undo: an episode measures the skill, not the rules.

    Args:
        scenario: the scenario.
        skill: the skill's name.
        policy: the skill's policy.
        key_points: the robot kinematics for the safety supervisor.

    Returns:
        The compiled tree.

    Raises:
        KeyError: when the scenario has no such skill.
    """
    spec = scenario.skills[skill]
    builder = _Builder(scenario, _OnePolicy(policy), blackboard.new_namespace(scenario.id))
    leaf = SkillLeaf(spec, policy, builder.namespace, role=Role.TARGET)
    return builder.guarded(leaf, key_points)
