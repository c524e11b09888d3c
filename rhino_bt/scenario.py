"""The Scenario types: the ground floor that every stage of rhino-bt reads.

A *scenario* (docs/dsl.md) says what the robot's hands may hold, which extra world variables
exist, which skills there are with their start conditions and end transitions, which human
intention leads to which skill, and the planner and safety parameters. A *script* is an
intention timeline played against a scenario, with what is expected to happen.

These are plain frozen dataclasses with every default already applied: ``dsl/`` builds them
from YAML (and is the only place that knows YAML), everything downstream only reads them.
Each value that a later stage may complain about keeps its :class:`~rhino_bt.errors.Mark`, so
that a missing checkpoint found at run time still names the scenario line.

Vocabulary:

- *variable*: a hand (``left``, ``right``) or a world-state variable (``lamp``).
- *value*: what a hand holds (``empty`` or an object) or a state value (``on``).
- *condition*: a map variable -> required value; absent variables are ``any``.
- *transition*: a map variable -> new value; absent variables are unchanged (``-``).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from enum import Enum
from pathlib import Path
from types import MappingProxyType

from rhino_bt.errors import Mark

HANDS: tuple[str, str] = ("left", "right")
"""The hands, in the paper's ``[L, R]`` order."""

EMPTY = "empty"
"""The value of a hand that holds nothing."""

ANY = "any"
"""In a list-form condition: no requirement on this hand."""

UNCHANGED = "-"
"""In a list-form transition: this hand keeps what it holds."""

TOGGLE = "toggle"
"""In ``effects``: flip a two-valued world variable (``lamp: toggle`` turns on to off, off to on)."""

IDLE = "idle"
"""The idle skill and the idle intention: both exist without being declared."""

CANCEL = "cancel"
"""The conventional name of the cancel intention (any intention may be ``{cancel: true}``)."""

Condition = Mapping[str, str]
"""variable -> required value; variables not named are ``any``."""

Transition = Mapping[str, str]
"""variable -> value after the skill succeeds (or ``toggle``); variables not named are unchanged."""


def frozen_map(items: Mapping[str, str] | None = None) -> Mapping[str, str]:
    """A read-only copy of a str -> str map, for use in frozen dataclasses."""
    return MappingProxyType(dict(items or {}))


class SkillKind(str, Enum):
    """What a skill is, which decides how the runtime rules treat it (docs/semantics.md)."""

    MANIPULATION = "manipulation"
    """Changes what the hands hold; interrupted by rule 6, ends on success or timeout."""
    MOTION = "motion"
    """An expressive motion mirroring the human's gesture; ends when the gesture stops."""
    IDLE = "idle"
    """Holds the pose that fits what the hands hold (rule 9)."""


class Arm(str, Enum):
    """Which arm a skill moves."""

    LEFT = "left"
    RIGHT = "right"
    DUAL = "dual"
    NONE = "none"


class OnInterrupt(str, Enum):
    """What happens to a running manipulation skill when another intention is accepted."""

    REVERSE = "reverse"
    """Run the reverse skill, whatever its start condition; on its success restore the start."""
    RETURN_TO_START = "return_to_start"
    """Drive back to the joint pose saved when the skill started; occupancy unchanged."""
    FINISH = "finish"
    """Let the skill complete, then serve the new intention."""
    NONE = "none"
    """Let the skill complete and drop the new intention."""


class SkillResult(str, Enum):
    """How one run of a skill ended."""

    SUCCESS = "success"
    TIMEOUT = "timeout"
    INTERRUPTED = "interrupted"
    """A manipulation stopped by rule 6 (its reverse or return-to-start follows)."""
    ENDED = "ended"
    """A motion (or idle) that ended because the human moved on."""
    FAILED = "failed"
    """The policy could not go on (a fault); occupancy unchanged."""


@dataclass(frozen=True)
class SuccessSpec:
    """When a manipulation skill counts as done: after ``warmup_s``, progress > ``threshold``."""

    threshold: float = 0.85
    warmup_s: float = 2.0


@dataclass(frozen=True)
class PolicySpec:
    """Which policy runs a skill.

    Args:
        type: ``act``, ``diffusion``, ``scripted``, ``replay``, ``idle`` or ``timed``.
        checkpoint: path of the weights, relative to the scenario file's folder, or None.
        params: any further policy-specific settings, as written.
        mark: where the policy was declared (for errors about a missing checkpoint).
    """

    type: str = "scripted"
    checkpoint: str | None = None
    params: Mapping[str, object] = field(default_factory=lambda: MappingProxyType({}))
    mark: Mark = field(default=Mark("<default>"), compare=False)


@dataclass(frozen=True)
class IntentionModelSpec:
    """The learned intention model a scenario names (``intention_model:``), for ``--intention
    learned``.

    Args:
        checkpoint: the model file, relative to the scenario file's folder.
        type: the model's family (``transformer``: the paper's intention transformer).
        mark: where the checkpoint is named (for errors about the file).
    """

    checkpoint: str
    type: str = "transformer"
    mark: Mark = field(default=Mark("<default>"), compare=False)


@dataclass(frozen=True)
class Skill:
    """One skill of a scenario, with every default of docs/dsl.md applied.

    Args:
        name: the skill's id (``pick_can``).
        kind: manipulation, motion or idle.
        arm: which arm it moves.
        start: hand condition that must hold before it starts.
        end: hand transition applied on success.
        requires: world-state condition that must hold before it starts.
        effects: world-state transition applied on success.
        reverse: the skill that undoes it when interrupted, or None.
        on_interrupt: what an interruption does (rule 6).
        resolvable: whether the resolver may insert it as a prerequisite.
        timeout_s: a manipulation times out after this long; for a motion, None = no limit.
        success: the success threshold and warm-up.
        nominal_s: expected duration in seconds; the occupancy graph's edge weight.
        policy: which policy runs it.
        mark: where the skill was declared.
        marks: where each written key of the skill was, by key name.
    """

    name: str
    kind: SkillKind = SkillKind.MANIPULATION
    arm: Arm = Arm.RIGHT
    start: Condition = field(default_factory=frozen_map)
    end: Transition = field(default_factory=frozen_map)
    requires: Condition = field(default_factory=frozen_map)
    effects: Transition = field(default_factory=frozen_map)
    reverse: str | None = None
    on_interrupt: OnInterrupt = OnInterrupt.RETURN_TO_START
    resolvable: bool = True
    timeout_s: float | None = 15.0
    success: SuccessSpec = field(default_factory=SuccessSpec)
    nominal_s: float = 5.0
    policy: PolicySpec = field(default_factory=PolicySpec)
    mark: Mark = field(default=Mark("<default>"), compare=False)
    marks: Mapping[str, Mark] = field(default_factory=lambda: MappingProxyType({}), compare=False)

    @property
    def precondition(self) -> Condition:
        """Hands and world state together: what must hold for the skill to start."""
        return frozen_map({**self.start, **self.requires})

    @property
    def transition(self) -> Transition:
        """Hands and world state together: what success changes."""
        return frozen_map({**self.end, **self.effects})

    @property
    def is_manipulation(self) -> bool:
        """True for manipulation skills, the ones rules 1, 3, 6 and 8 treat specially."""
        return self.kind is SkillKind.MANIPULATION


@dataclass(frozen=True)
class IntentionCase:
    """One case of an intention: the skill it leads to when ``when`` holds.

    Args:
        when: condition on hands and state that selects this case (empty: always).
        skill: the target skill, or None for a cancel case.
        cancel: True when accepting this intention cancels (rule 4).
        mark: where the case was written.
    """

    when: Condition = field(default_factory=frozen_map)
    skill: str | None = None
    cancel: bool = False
    mark: Mark = field(default=Mark("<default>"), compare=False)


@dataclass(frozen=True)
class Intention:
    """A human intention and its cases, tried in order: the first whose ``when`` holds wins.

    Args:
        name: the class name the intention recogniser outputs (``pointing_can``).
        cases: at least one case.
        mark: where the intention was declared.
    """

    name: str
    cases: tuple[IntentionCase, ...]
    mark: Mark = field(default=Mark("<default>"), compare=False)

    @property
    def is_cancel(self) -> bool:
        """True when this intention cancels (rule 4)."""
        return any(case.cancel for case in self.cases)

    @property
    def is_context_dependent(self) -> bool:
        """True when the skill depends on what the hands hold (more than one case or a when)."""
        return len(self.cases) > 1 or bool(self.cases[0].when)


def _ticks(default: int, minimum: int = 1) -> int:
    """A parameter counted in ticks: its default and the least a scenario may give it (the
    bounds :mod:`rhino_bt.dsl.scenario_reader` checks, from the field's metadata)."""
    return field(default=default, metadata={"minimum": minimum})


def _metres(default: float, *, above_zero: bool) -> float:
    """A distance parameter (m): its default; a scenario may give it no less than 0, and not 0
    itself when ``above_zero``."""
    return field(default=default, metadata={"low": 0.0, "low_open": above_zero})


@dataclass(frozen=True)
class PlannerParams:
    """The debouncer and acceptance parameters of docs/semantics.md, in ticks."""

    window: int = _ticks(5)
    stable_frames: int = _ticks(20)
    interrupt_frames: int = _ticks(30)
    cancel_frames: int = _ticks(20)
    cooldown_frames: int = _ticks(30, minimum=0)


@dataclass(frozen=True)
class SafetyParams:
    """The safety supervisor's parameters (docs/safety.md)."""

    threshold_m: float = _metres(0.10, above_zero=True)
    resume_margin_m: float = _metres(0.02, above_zero=False)
    resume_frames: int = _ticks(5)
    perception_timeout_frames: int = _ticks(3)


DEFAULT_RATE_HZ = 30.0
"""The tick rate of a scenario that names none (the paper's 30 Hz)."""


@dataclass(frozen=True)
class Scenario:
    """A whole scenario, validated, with defaults applied.

    Args:
        id: the scenario's id (``dining``).
        title: a human title.
        robot: the robot profile's name (``h1``).
        world: the simulated world's name.
        rate_hz: the tick rate.
        hands: objects each hand may hold (``empty`` is implied), in ``HANDS`` order.
        state: world variables and their possible values, in declaration order.
        initial: the initial value of every hand and state variable.
        planner: debouncer and acceptance parameters.
        safety: safety supervisor parameters.
        skills: every skill by name, in declaration order, ``idle`` included.
        intentions: every intention by name, in declaration order, ``idle`` included.
        intention_model: the learned intention model it names, or None.
        source: the file the scenario was read from.
        mark: where the scenario starts.
    """

    id: str
    title: str = ""
    robot: str = "h1"
    world: str = ""
    rate_hz: float = DEFAULT_RATE_HZ
    hands: Mapping[str, tuple[str, ...]] = field(default_factory=lambda: MappingProxyType({}))
    state: Mapping[str, tuple[str, ...]] = field(default_factory=lambda: MappingProxyType({}))
    initial: Mapping[str, str] = field(default_factory=frozen_map)
    planner: PlannerParams = field(default_factory=PlannerParams)
    safety: SafetyParams = field(default_factory=SafetyParams)
    skills: Mapping[str, Skill] = field(default_factory=lambda: MappingProxyType({}))
    intentions: Mapping[str, Intention] = field(default_factory=lambda: MappingProxyType({}))
    intention_model: IntentionModelSpec | None = None
    source: str = "<memory>"
    mark: Mark = field(default=Mark("<memory>"), compare=False)

    @property
    def variables(self) -> tuple[str, ...]:
        """Hands first (left, right), then world-state variables in declaration order."""
        return tuple(self.hands) + tuple(self.state)

    def domain(self, variable: str) -> tuple[str, ...]:
        """The values a variable may take (``empty`` first for a hand).

        Raises:
            KeyError: for an unknown variable.
        """
        if variable in self.hands:
            return (EMPTY, *self.hands[variable])
        return self.state[variable]

    @property
    def period_s(self) -> float:
        """Seconds between ticks."""
        return 1.0 / self.rate_hz

    def resolve(self, path: str) -> Path:
        """A path the scenario names (a checkpoint), relative to its file's folder."""
        out = Path(path).expanduser()
        return out if out.is_absolute() else Path(self.source).parent / out


def motion_intentions(scenario: Scenario) -> dict[str, str]:
    """Each motion skill of ``scenario`` and the intention that asks for it (its first case).

    Args:
        scenario: the scenario.

    Returns:
        skill name -> intention name, for every motion skill some intention maps to.
    """
    out: dict[str, str] = {}
    for intention, spec in scenario.intentions.items():
        for case in spec.cases:
            skill = scenario.skills.get(case.skill) if case.skill else None
            if skill is not None and skill.kind is SkillKind.MOTION and skill.name not in out:
                out[skill.name] = intention
    return out


# --------------------------------------------------------------------------- scripts


@dataclass(frozen=True)
class IntentionEvent:
    """The human shows ``intention`` from ``t`` for ``hold_s`` seconds, then idles."""

    t: float
    intention: str
    hold_s: float = 1.0
    mark: Mark = field(default=Mark("<default>"), compare=False)


@dataclass(frozen=True)
class HandNearEvent:
    """A human hand is inside the safety distance from ``t`` for ``duration_s`` seconds."""

    t: float
    duration_s: float
    mark: Mark = field(default=Mark("<default>"), compare=False)


@dataclass(frozen=True)
class PerceptionLostEvent:
    """No human observation from ``t`` for ``duration_s`` seconds."""

    t: float
    duration_s: float
    mark: Mark = field(default=Mark("<default>"), compare=False)


@dataclass(frozen=True)
class OutcomeEvent:
    """``--dry`` only: the next run of ``skill`` started at or after ``t`` ends with ``result``."""

    t: float
    skill: str
    result: SkillResult
    mark: Mark = field(default=Mark("<default>"), compare=False)


@dataclass(frozen=True)
class DisturbEvent:
    """The human disturbs the robot's work from ``t``: ``kind`` for ``hold_s`` seconds.

    The kinds each simulated world offers are in :data:`rhino_bt.worlds.DISTURB_OBJECTS`.
    ``take_can`` and ``snatch_sponge``: the human reaches for the object, takes it, holds it
    for ``hold_s`` and puts it back where it was. ``cover_paper``: a hand lies on the paper for
    ``hold_s``. ``touch_plate``: a fingertip touches the plate for ``hold_s``. The reach to the
    object and back comes on top of ``hold_s`` (see docs/sim.md).
    """

    t: float
    kind: str
    hold_s: float = 2.0
    mark: Mark = field(default=Mark("<default>"), compare=False)


TAKE_WITHIN_S = 10.0
"""How long a ``take`` event's human waits for the robot's offer by default (s)."""


@dataclass(frozen=True)
class TakeEvent:
    """The human takes ``obj`` when the robot hands it over.

    From ``t``, for up to ``within_s`` seconds, the human waits for the robot to hold ``obj``
    out; then it reaches for it with the hand on its side, takes it and keeps it (a later
    handing gesture can give it back). No offer in that window: nothing happens. ``--dry``
    has no objects and ignores it.
    """

    t: float
    obj: str
    within_s: float = TAKE_WITHIN_S
    mark: Mark = field(default=Mark("<default>"), compare=False)


TimelineEvent = IntentionEvent | HandNearEvent | PerceptionLostEvent | OutcomeEvent | DisturbEvent | TakeEvent


ExpectedResult = SkillResult | tuple[SkillResult, ...]
"""What ``expect.results`` says of one skill: the result of its last run, or of every run in order."""


@dataclass(frozen=True)
class Expectation:
    """What ``--check`` verifies at the end of a run; None fields are not checked.

    Args:
        skills: the skills started, in order (prerequisites and reverses included).
        results: per skill, the result of its last ended run (one result), or the results of
            all its ended runs in the order they ran (a tuple).
        final: the final value of some hands and state variables.
        refused: the intentions refused for lack of a path, in order.
    """

    skills: tuple[str, ...] | None = None
    results: Mapping[str, ExpectedResult] | None = None
    final: Mapping[str, str] | None = None
    refused: tuple[str, ...] | None = None
    mark: Mark = field(default=Mark("<default>"), compare=False)


@dataclass(frozen=True)
class PeopleSpec:
    """Which simulated person performs the gestures."""

    seed: int = 0


@dataclass(frozen=True)
class Script:
    """An intention timeline played against a scenario.

    Args:
        scenario: the scenario it plays against, already loaded and validated.
        duration_s: how long the run lasts.
        timeline: the events, sorted by time (stable for equal times).
        expect: what ``--check`` verifies, or None.
        people: which simulated person performs it.
        source: the file the script was read from.
    """

    scenario: Scenario
    duration_s: float
    timeline: tuple[TimelineEvent, ...] = ()
    expect: Expectation | None = None
    people: PeopleSpec = field(default_factory=PeopleSpec)
    source: str = "<memory>"
    mark: Mark = field(default=Mark("<memory>"), compare=False)
