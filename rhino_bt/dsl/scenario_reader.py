"""Building a :class:`~rhino_bt.scenario.Scenario` from YAML nodes, checking as it goes.

Reading order does not follow the file: hands and state are read first (every condition is
checked against them), then skills, then intentions (which name skills). Every problem is
reported and reading goes on with the field's default, so one run finds them all. The
cross-skill checks (reverse pairs, reachability) live in :mod:`rhino_bt.dsl.checks`.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass, field, fields
from functools import partial
from types import MappingProxyType
from typing import Any

from yaml.nodes import MappingNode, Node, ScalarNode, SequenceNode

from rhino_bt.dsl.checks import check_scenario
from rhino_bt.dsl.reader import VALUE_RE, Entry, Reader, describe, is_null, plain_value
from rhino_bt.errors import Mark, did_you_mean
from rhino_bt.robots.h1 import PROFILES
from rhino_bt.scenario import (
    ANY,
    EMPTY,
    HANDS,
    IDLE,
    TOGGLE,
    UNCHANGED,
    Arm,
    Intention,
    IntentionCase,
    IntentionModelSpec,
    OnInterrupt,
    PlannerParams,
    PolicySpec,
    SafetyParams,
    Scenario,
    Skill,
    SkillKind,
    SuccessSpec,
    frozen_map,
)
from rhino_bt.worlds import WORLD_NAMES

SCENARIO_KEYS = (
    "scenario", "title", "robot", "world", "rate_hz", "hands", "state", "initial",
    "planner", "safety", "skills", "intentions", "intention_model",
)  # fmt: skip
SKILL_KEYS = (
    "kind", "arm", "start", "end", "requires", "effects", "reverse", "on_interrupt",
    "resolvable", "timeout_s", "success", "nominal_s", "policy",
)  # fmt: skip
CASE_KEYS = ("when", "skill", "cancel")
INTENTION_MODEL_KEYS = ("type", "checkpoint")
INTENTION_MODEL_TYPES = ("transformer",)
POLICY_TYPES = ("act", "diffusion", "scripted", "replay", "idle", "timed")
KINDS = tuple(k.value for k in SkillKind)
ARMS = tuple(a.value for a in Arm)
ON_INTERRUPT = tuple(o.value for o in OnInterrupt)
DEFAULT_ROBOT = "h1"


def idle_skill() -> Skill:
    """The idle skill that every scenario has unless it declares its own."""
    return Skill(
        name=IDLE,
        kind=SkillKind.IDLE,
        arm=Arm.NONE,
        policy=PolicySpec(type="idle"),
        timeout_s=None,
        resolvable=False,
    )


def idle_intention() -> Intention:
    """The idle intention that every scenario has unless it declares its own."""
    return Intention(IDLE, (IntentionCase(skill=IDLE),))


@dataclass
class Domains:
    """What each variable may hold: hands (objects, ``empty`` implied) and state values."""

    hands: dict[str, tuple[str, ...]] = field(default_factory=lambda: {h: () for h in HANDS})
    state: dict[str, tuple[str, ...]] = field(default_factory=dict)

    def domain(self, variable: str) -> tuple[str, ...]:
        """The values of a variable (``empty`` first for a hand)."""
        if variable in self.hands:
            return (EMPTY, *self.hands[variable])
        return self.state[variable]

    @property
    def variables(self) -> tuple[str, ...]:
        """Hands, then state variables."""
        return (*self.hands, *self.state)


@dataclass
class ReadSkill:
    """A skill as read, with what is needed to check it against the others."""

    skill: Skill
    conditions_ok: bool
    """False when start, end, requires or effects had an error (skip the reverse check)."""


# --------------------------------------------------------------------------- conditions


def read_assignment(
    r: Reader,
    node: Node,
    what: str,
    domains: Domains,
    variables: tuple[str, ...],
    *,
    wildcard: str | None,
    list_form: bool,
    misplaced: Callable[[str], str] | None = None,
    toggle: bool = False,
) -> tuple[dict[str, str], bool]:
    """Read a condition or a transition in map form (or ``[left, right]`` list form).

    Args:
        r: the reader.
        node: the value node.
        what: the key's name, for messages (``start``).
        domains: the declared values.
        variables: the variables this key may name.
        wildcard: ``any`` (no requirement) or ``-`` (unchanged); such entries are dropped.
        list_form: whether ``[left, right]`` is accepted.
        misplaced: a hint for a known variable that belongs to another key.
        toggle: whether ``toggle`` may flip a two-valued variable (``effects``).

    Returns:
        The assignment without wildcard entries, and whether it was read without error.
    """
    before = r.error_count
    pairs: list[tuple[str, Node, Node]] = []
    if list_form and isinstance(node, SequenceNode):
        if len(node.value) != len(HANDS):
            r.error(
                node,
                f"{what} in list form needs exactly 2 values [left, right], found {len(node.value)}",
                f"or write a map such as {{right: {EMPTY}}}",
            )
            return {}, False
        pairs = [(hand, item, item) for hand, item in zip(HANDS, node.value, strict=True)]
    elif list_form and not isinstance(node, MappingNode) and not is_null(node):
        r.error(node, f"expected [left, right] or a map for {what}, found {describe(node)}")
        return {}, False
    else:
        entries = r.mapping(node, what)
        if entries is None:
            return {}, False
        for entry in entries.values():
            if entry.key not in variables:
                if entry.key in domains.variables and misplaced is not None:
                    r.error(
                        entry.key_node,
                        f"'{entry.key}' cannot be set in {what}",
                        misplaced(entry.key),
                    )
                else:
                    r.error(
                        entry.key_node,
                        f"unknown variable '{entry.key}' in {what}",
                        did_you_mean(entry.key, variables),
                    )
                continue
            pairs.append((entry.key, entry.key_node, entry.value))
    result: dict[str, str] = {}
    for variable, _key_node, value_node in pairs:
        value = r.scalar(value_node, f"{variable} in {what}")
        if value is None:
            continue
        domain = domains.domain(variable)
        other = UNCHANGED if wildcard == ANY else ANY
        if value == wildcard:
            continue
        if value == other and value not in domain:
            meaning = _WILDCARD_MEANING[other]
            fix = (
                f"write '{wildcard}' for {_WILDCARD_MEANING[wildcard]}"
                if wildcard
                else ("give a value: " + ", ".join(domain))
            )
            r.error(value_node, f"'{value}' ({meaning}) is not allowed in {what}", fix)
            continue
        if toggle and value == TOGGLE and value not in domain:
            if len(domain) != 2:
                r.error(
                    value_node,
                    f"'{TOGGLE}' flips a variable with exactly two values; '{variable}' has {len(domain)}",
                    "name the value it takes instead",
                )
                continue
            result[variable] = value
            continue
        if value not in domain:
            hint = did_you_mean(value, domain)
            if wildcard and not hint.startswith("did you mean"):
                hint += f", or '{wildcard}'"
            if variable in domains.hands:
                r.error(value_node, f"the {variable} hand may not hold '{value}'", hint)
            else:
                r.error(value_node, f"'{value}' is not a value of '{variable}'", hint)
            continue
        result[variable] = value
    return result, r.error_count == before


_WILDCARD_MEANING = {ANY: "no requirement", UNCHANGED: "unchanged"}


# --------------------------------------------------------------------------- top level


def read_scenario(r: Reader, root: Node) -> Scenario | None:
    """Build a scenario from the root node, reporting every problem to ``r``.

    Returns:
        The scenario (with defaults in place of broken values) or None when the root is not
        a map or has no usable id. Callers must look at ``r``'s errors either way.
    """
    if not isinstance(root, MappingNode):
        r.error(
            root,
            f"expected a map at the top of the scenario, found {describe(root)}",
            "a scenario starts with 'scenario: NAME'",
        )
        return None
    top = r.mapping(root, "the scenario")
    if top is None:  # pragma: no cover - root is a map
        return None
    r.known_keys(top, SCENARIO_KEYS, "the scenario")

    scenario_id = ""
    if "scenario" not in top:
        r.error(root, "missing key 'scenario' (the scenario's id)", "add e.g. 'scenario: dining'")
    else:
        node = top["scenario"].value
        if isinstance(node, ScalarNode) and str(node.value).endswith((".yaml", ".yml")):
            r.error(
                node,
                "this file is a script: its 'scenario' names a scenario file",
                "a scenario's id is a name such as 'dining'; run scripts as scripts",
            )
            return None
        text = r.name(node, "scenario id")
        if text is not None:
            scenario_id = text
    title = _opt_string(r, top, "title", "")
    robot = _read_robot(r, top)
    world = _read_world(r, top)
    rate_hz = 30.0
    if "rate_hz" in top:
        value = r.number(top["rate_hz"].value, "rate_hz", low=0.0, low_open=True, high=1000.0)
        if value is not None:
            rate_hz = value

    domains = Domains()
    if "hands" in top:
        _read_hands(r, top["hands"].value, domains)
    if "state" in top:
        _read_state(r, top["state"].value, domains)
    initial = _read_initial(r, top.get("initial"), domains)
    planner = PlannerParams(**_read_params(r, top.get("planner"), "planner", PlannerParams))
    safety = SafetyParams(**_read_params(r, top.get("safety"), "safety", SafetyParams))

    read_skills: dict[str, ReadSkill] = {}
    if "skills" in top:
        read_skills = _read_skills(r, top["skills"].value, domains)
    if IDLE not in read_skills:
        read_skills[IDLE] = ReadSkill(idle_skill(), True)
    skill_names = tuple(read_skills)
    _check_reverse_names(r, read_skills)

    intentions: dict[str, Intention] = {}
    if "intentions" in top:
        intentions = _read_intentions(r, top["intentions"].value, domains, skill_names)
    if IDLE not in intentions:
        intentions[IDLE] = idle_intention()
    intention_model = _read_intention_model(r, top["intention_model"].value) if "intention_model" in top else None

    scenario = Scenario(
        id=scenario_id,
        title=title,
        robot=robot,
        world=world,
        rate_hz=rate_hz,
        hands=MappingProxyType(dict(domains.hands)),
        state=MappingProxyType(dict(domains.state)),
        initial=frozen_map(initial),
        planner=planner,
        safety=safety,
        skills=MappingProxyType({n: rs.skill for n, rs in read_skills.items()}),
        intentions=MappingProxyType(intentions),
        intention_model=intention_model,
        source=r.file,
        mark=r.mark(root),
    )

    check_scenario(r, scenario, {n for n, rs in read_skills.items() if rs.conditions_ok})
    return scenario


def _opt_string(r: Reader, top: dict[str, Entry], key: str, default: str) -> str:
    if key not in top:
        return default
    if is_null(top[key].value):
        return default
    text = r.string(top[key].value, key)
    return default if text is None else text


def _read_robot(r: Reader, top: dict[str, Entry]) -> str:
    """The robot profile's name: one of ``rhino_bt.robots.h1.PROFILES`` (``h1`` when not given)."""

    robot = _opt_string(r, top, "robot", DEFAULT_ROBOT)
    if robot in PROFILES:
        return robot
    r.error(
        top["robot"].value,
        f"unknown robot '{robot}'",
        f"{did_you_mean(robot, PROFILES)}; a new robot needs a profile in PROFILES of rhino_bt/robots/h1.py",
    )
    return DEFAULT_ROBOT


def _read_world(r: Reader, top: dict[str, Entry]) -> str:
    """The simulated world's name (``""``: none).

    A near miss of a simulated world (``dinning``) is an error with a did-you-mean; any other
    name is a warning, since only the simulation needs a world (``--dry`` and ``--robot h1``
    run without one, and a scenario for a real room may name it).
    """
    world = _opt_string(r, top, "world", "")
    if not world or world in WORLD_NAMES:
        return world
    node = top["world"].value
    hint = did_you_mean(world, WORLD_NAMES)
    if hint.startswith("did you mean"):
        r.error(node, f"unknown world '{world}'", hint)
    else:
        r.warn(
            node,
            f"the simulation has no world '{world}'",
            f"tick --sim, eval and sim-bridge need one of: {', '.join(WORLD_NAMES)}; "
            "tick --dry and --robot h1 run without it",
        )
    return world


Reserved = Mapping[str, tuple[Callable[[Node, str, str], None], str, str]]
"""Words with a meaning of their own -> how one listed is reported: ``Reader.error`` or
``Reader.warn``, the message and the hint."""


def _read_declared(
    r: Reader,
    node: Node,
    key: str,
    meaning: str,
    read: Callable[[Node], str | None],
    reserved: Reserved,
    kind: str,
    owner: str,
) -> tuple[str, ...] | None:
    """The words a declaration lists (a hand's objects, a state variable's values), in order.

    Every item is read by ``read`` (it reports a malformed one); a reserved word is reported as
    ``reserved`` says and a word listed again is an error at the repeat, and both are left out,
    so that the rest of the scenario is checked against the words that are meant.

    Args:
        r: the reader.
        node: the list's node.
        key: the key, for messages (``hands.left``, ``state.lamp``).
        meaning: what the list holds, for the hint of a list written without brackets.
        read: one item's word, or None when it is unusable (reported).
        reserved: the words that may not be listed.
        kind, owner: what a word is and whose (``object``, ``the left hand``), for messages.

    Returns:
        The distinct words, or None when the node is not a list.
    """
    items = r.listed(node, key, meaning)
    if items is None:
        return None
    words: list[str] = []
    for item in items:
        word = read(item)
        if word is None:
            continue
        if word in reserved:
            report, message, hint = reserved[word]
            report(item, message, hint)
            continue
        if word in words:
            r.error(item, f"{kind} '{word}' listed twice for {owner}")
            continue
        words.append(word)
    return tuple(words)


def _named(r: Reader, node: Node, what: str, kind: str) -> Iterator[tuple[str, Entry]]:
    """The entries of the map ``what`` (``skills``) whose keys are names, with their names: a key
    that is no name (``kind``, ``skill name``) is reported and left out.

    One entry at a time, so that the caller reads each before the next key is checked.
    """
    entries = r.mapping(node, what)
    for entry in (entries or {}).values():
        name = r.name(entry.key_node, kind)
        if name is not None:
            yield name, entry


def _read_hands(r: Reader, node: Node, domains: Domains) -> None:
    entries = r.mapping(node, "hands")
    if entries is None:
        return
    reserved: Reserved = {
        EMPTY: (r.warn, f"'{EMPTY}' need not be listed", f"every hand may be {EMPTY}"),
        ANY: (r.error, f"'{ANY}' cannot be an object", "it means no requirement"),
    }
    for entry in entries.values():
        hand = entry.key
        if hand not in HANDS:
            r.error(entry.key_node, f"unknown hand '{hand}'", did_you_mean(hand, HANDS))
            continue
        owner = f"the {hand} hand"
        read = partial(r.name, what=f"object of {owner}")
        meaning = f"the objects {owner} may hold"
        objects = _read_declared(r, entry.value, f"hands.{hand}", meaning, read, reserved, "object", owner)
        if objects is not None:
            domains.hands[hand] = objects


def _read_state_value(r: Reader, node: Node, name: str) -> str | None:
    """One value of state variable ``name``: letters, digits and '_' (:data:`VALUE_RE`)."""
    value = r.scalar(node, f"value of '{name}'")
    if value is not None and not VALUE_RE.match(value):
        r.error(node, f"invalid value '{value}' of '{name}'", "a value is letters, digits and '_'")
        return None
    return value


def _read_state(r: Reader, node: Node, domains: Domains) -> None:
    reserved: Reserved = {ANY: (r.error, f"'{ANY}' cannot be a state value", "it means no requirement")}
    for name, entry in _named(r, node, "state", "state variable"):
        if name in HANDS:
            r.error(
                entry.key_node,
                f"'{name}' is a hand, not a state variable",
                "declare what hands hold under 'hands'",
            )
            continue
        read = partial(_read_state_value, r, name=name)
        meaning = f"every value '{name}' may take"
        values = _read_declared(r, entry.value, f"state.{name}", meaning, read, reserved, "value", f"'{name}'")
        if values is None:
            continue
        if not values:
            r.error(
                entry.value,
                f"state variable '{name}' needs at least one value",
                f"e.g. {name}: [on, off]",
            )
            continue
        domains.state[name] = values


def _read_initial(r: Reader, entry: Entry | None, domains: Domains) -> dict[str, str]:
    initial = {v: domains.domain(v)[0] for v in domains.variables}
    if entry is None:
        return initial
    values, _ = read_assignment(r, entry.value, "initial", domains, domains.variables, wildcard=None, list_form=False)
    initial.update(values)
    return initial


def _read_params(
    r: Reader, entry: Entry | None, what: str, params: type[PlannerParams | SafetyParams]
) -> dict[str, Any]:
    """The written keys of ``planner`` or ``safety`` (the dataclass fills in the rest), each
    within the bounds its field declares (:class:`~rhino_bt.scenario.PlannerParams`)."""
    if entry is None:
        return {}
    entries = r.mapping(entry.value, what)
    if entries is None:
        return {}
    r.known_keys(entries, (f.name for f in fields(params)), what)
    values: dict[str, Any] = {}
    for f in fields(params):
        if f.name not in entries:
            continue
        node = entries[f.name].value
        label = f"{what}.{f.name}"
        value: float | int | None
        if "minimum" in f.metadata:
            value = r.integer(node, label, minimum=f.metadata["minimum"])
        else:
            value = r.number(node, label, low=f.metadata["low"], low_open=f.metadata["low_open"])
        if value is not None:
            values[f.name] = value
    return values


# --------------------------------------------------------------------------- skills


def _read_skills(r: Reader, node: Node, domains: Domains) -> dict[str, ReadSkill]:
    return {name: _read_skill(r, name, entry, domains) for name, entry in _named(r, node, "skills", "skill name")}


def _hands_only(kind: str) -> Callable[[str], str]:
    return lambda v: f"'{v}' is a world-state variable: put it in {kind}"


def _state_only(kind: str) -> Callable[[str], str]:
    return lambda v: f"'{v}' is a hand: put it in {kind}"


def _read_skill(r: Reader, name: str, entry: Entry, domains: Domains) -> ReadSkill:
    mark = r.mark(entry.key_node)
    what = f"skill '{name}'"
    fields = r.mapping(entry.value, what)
    if fields is None:
        return ReadSkill(Skill(name=name, mark=mark), False)
    r.known_keys(fields, SKILL_KEYS, what)
    marks = {key: r.mark(e.value) for key, e in fields.items() if key in SKILL_KEYS}

    kind = SkillKind.MANIPULATION
    if "kind" in fields:
        text = r.choice(fields["kind"].value, f"kind of {what}", KINDS)
        if text is not None:
            kind = SkillKind(text)
    arm = Arm.NONE if kind is SkillKind.IDLE else Arm.RIGHT
    if "arm" in fields:
        text = r.choice(fields["arm"].value, f"arm of {what}", ARMS)
        if text is not None:
            arm = Arm(text)

    ok = True
    hands = tuple(domains.hands)
    state = tuple(domains.state)
    # key: (variables it may name, its wildcard, list form allowed, where misplaced ones go, toggle)
    forms = {
        "start": (hands, ANY, True, _hands_only("requires"), False),
        "end": (hands, UNCHANGED, True, _hands_only("effects"), False),
        "requires": (state, ANY, False, _state_only("start"), False),
        "effects": (state, UNCHANGED, False, _state_only("end"), True),
    }
    assignments: dict[str, dict[str, str]] = {key: {} for key in forms}
    for key, (variables, wildcard, list_form, misplaced, toggle) in forms.items():
        if key not in fields:
            continue
        assignments[key], good = read_assignment(
            r,
            fields[key].value,
            f"{key} of {what}",
            domains,
            variables,
            wildcard=wildcard,
            list_form=list_form,
            misplaced=misplaced,
            toggle=toggle,
        )
        ok = ok and good
    start, end = assignments["start"], assignments["end"]
    requires, effects = assignments["requires"], assignments["effects"]

    reverse: str | None = None
    if "reverse" in fields and not is_null(fields["reverse"].value):
        reverse = r.name(fields["reverse"].value, f"reverse of {what}")
    on_interrupt = OnInterrupt.REVERSE if reverse is not None else OnInterrupt.RETURN_TO_START
    if "on_interrupt" in fields:
        text = r.choice(fields["on_interrupt"].value, f"on_interrupt of {what}", ON_INTERRUPT)
        if text is not None:
            on_interrupt = OnInterrupt(text)
            written = "reverse" in fields and not is_null(fields["reverse"].value)
            if on_interrupt is OnInterrupt.REVERSE and not written:
                r.error(
                    fields["on_interrupt"].value,
                    f"on_interrupt: reverse but {what} has no reverse",
                    "add 'reverse: SKILL' or choose return_to_start, finish or none",
                )

    resolvable = kind is not SkillKind.IDLE
    if "resolvable" in fields:
        flag = r.boolean(fields["resolvable"].value, f"resolvable of {what}")
        if flag is not None:
            resolvable = flag

    timeout_s: float | None = 15.0 if kind is SkillKind.MANIPULATION else None
    if "timeout_s" in fields:
        node = fields["timeout_s"].value
        timeout_s = None if is_null(node) else r.number(node, f"timeout_s of {what}", low=0.0, low_open=True)
        if timeout_s is None and not is_null(node):
            timeout_s = 15.0 if kind is SkillKind.MANIPULATION else None

    success = SuccessSpec()
    if "success" in fields:
        success = _read_success(r, fields["success"].value, what)

    nominal_s = 5.0
    if "nominal_s" in fields:
        value = r.number(fields["nominal_s"].value, f"nominal_s of {what}", low=0.0, low_open=True)
        if value is not None:
            nominal_s = value

    policy = PolicySpec(type="idle" if kind is SkillKind.IDLE else "scripted", mark=mark)
    if "policy" in fields:
        policy, checkpoint_mark = _read_policy(r, fields["policy"].value, what)
        if checkpoint_mark is not None:
            marks["policy.checkpoint"] = checkpoint_mark

    skill = Skill(
        name=name,
        kind=kind,
        arm=arm,
        start=frozen_map(start),
        end=frozen_map(end),
        requires=frozen_map(requires),
        effects=frozen_map(effects),
        reverse=reverse,
        on_interrupt=on_interrupt,
        resolvable=resolvable,
        timeout_s=timeout_s,
        success=success,
        nominal_s=nominal_s,
        policy=policy,
        mark=mark,
        marks=MappingProxyType(marks),
    )
    return ReadSkill(skill, ok)


def _read_success(r: Reader, node: Node, what: str) -> SuccessSpec:
    entries = r.mapping(node, f"success of {what}")
    if entries is None:
        return SuccessSpec()
    r.known_keys(entries, ("threshold", "warmup_s"), f"success of {what}")
    default = SuccessSpec()
    threshold = default.threshold
    warmup_s = default.warmup_s
    if "threshold" in entries:
        value = r.number(
            entries["threshold"].value,
            f"success.threshold of {what}",
            low=0.0,
            low_open=True,
            high=1.0,
        )
        threshold = threshold if value is None else value
    if "warmup_s" in entries:
        value = r.number(entries["warmup_s"].value, f"success.warmup_s of {what}", low=0.0)
        warmup_s = warmup_s if value is None else value
    return SuccessSpec(threshold=threshold, warmup_s=warmup_s)


def _read_policy(r: Reader, node: Node, what: str) -> tuple[PolicySpec, Mark | None]:
    mark = r.mark(node)
    if isinstance(node, ScalarNode) and not is_null(node):
        text = r.choice(node, f"policy type of {what}", POLICY_TYPES)
        return PolicySpec(type=text or "scripted", mark=mark), None
    entries = r.mapping(node, f"policy of {what}")
    if entries is None:
        return PolicySpec(mark=mark), None
    policy_type = "scripted"
    if "type" in entries:
        text = r.choice(entries["type"].value, f"policy type of {what}", POLICY_TYPES)
        if text is not None:
            policy_type = text
    checkpoint: str | None = None
    checkpoint_mark: Mark | None = None
    if "checkpoint" in entries and not is_null(entries["checkpoint"].value):
        checkpoint = r.string(entries["checkpoint"].value, f"policy checkpoint of {what}")
        checkpoint_mark = r.mark(entries["checkpoint"].value)
    params: Mapping[str, object] = MappingProxyType(
        {k: plain_value(e.value) for k, e in entries.items() if k not in ("type", "checkpoint")}
    )
    return PolicySpec(type=policy_type, checkpoint=checkpoint, params=params, mark=mark), (checkpoint_mark)


def _read_intention_model(r: Reader, node: Node) -> IntentionModelSpec | None:
    """``intention_model: {checkpoint: PATH}`` (``type: transformer`` is the one family)."""
    if is_null(node):
        return None
    entries = r.mapping(node, "intention_model")
    if entries is None:
        return None
    r.known_keys(entries, INTENTION_MODEL_KEYS, "intention_model")
    model_type = "transformer"
    if "type" in entries:
        model_type = r.choice(entries["type"].value, "intention_model type", INTENTION_MODEL_TYPES) or model_type
    if "checkpoint" not in entries or is_null(entries["checkpoint"].value):
        r.error(node, "intention_model names no checkpoint",
                "add checkpoint: PATH (the model file, relative to the scenario file)")
        return None
    checkpoint = r.string(entries["checkpoint"].value, "intention_model checkpoint")
    if checkpoint is None:
        return None
    return IntentionModelSpec(checkpoint=checkpoint, type=model_type, mark=r.mark(entries["checkpoint"].value))


def _check_reverse_names(r: Reader, skills: dict[str, ReadSkill]) -> None:
    for rs in skills.values():
        skill = rs.skill
        if skill.reverse is None:
            continue
        where = skill.marks.get("reverse", skill.mark)
        if skill.reverse not in skills:
            r.error(
                where,
                f"unknown skill '{skill.reverse}' as reverse of '{skill.name}'",
                did_you_mean(skill.reverse, skills),
            )
            continue
        target = skills[skill.reverse].skill
        if not skill.is_manipulation:
            r.error(
                where,
                f"'{skill.name}' is a {skill.kind.value} skill and cannot have a reverse",
                "only manipulation skills are interrupted and reversed",
            )
        elif not target.is_manipulation:
            r.error(
                where,
                f"reverse '{target.name}' of '{skill.name}' is a {target.kind.value} skill",
                "a reverse must be a manipulation skill",
            )


# --------------------------------------------------------------------------- intentions


def _read_intentions(r: Reader, node: Node, domains: Domains, skills: tuple[str, ...]) -> dict[str, Intention]:
    intentions: dict[str, Intention] = {}
    for name, entry in _named(r, node, "intentions", "intention name"):
        cases = _read_cases(r, name, entry.value, domains, skills)
        if cases:
            intentions[name] = Intention(name, tuple(cases), mark=r.mark(entry.key_node))
    return intentions


def _read_cases(r: Reader, name: str, node: Node, domains: Domains, skills: tuple[str, ...]) -> list[IntentionCase]:
    what = f"intention '{name}'"
    if isinstance(node, SequenceNode):
        if not node.value:
            r.error(node, f"{what} has no cases", "write {skill: NAME} or a list of cases")
            return []
        cases = [_read_case(r, f"case {i + 1} of {what}", item, domains, skills) for i, item in enumerate(node.value)]
        return [c for c in cases if c is not None]
    if isinstance(node, ScalarNode) and not is_null(node):
        r.error(
            node,
            f"expected a map or a list of cases for {what}, found {describe(node)}",
            f"write {{skill: {node.value}}}",
        )
        return []
    case = _read_case(r, what, node, domains, skills)
    return [] if case is None else [case]


def _read_case(r: Reader, what: str, node: Node, domains: Domains, skills: tuple[str, ...]) -> IntentionCase | None:
    mark = r.mark(node)
    if is_null(node):
        r.error(node, f"{what} has no skill", "write {skill: NAME} or {cancel: true}")
        return None
    entries = r.mapping(node, what)
    if entries is None:
        return None
    r.known_keys(entries, CASE_KEYS, what)
    misspelt = any(key not in CASE_KEYS for key in entries)
    when: dict[str, str] = {}
    if "when" in entries:
        when, _ = read_assignment(
            r,
            entries["when"].value,
            f"when of {what}",
            domains,
            domains.variables,
            wildcard=ANY,
            list_form=True,
        )
    cancel_flag: bool | None = None
    if "cancel" in entries:
        cancel_flag = r.boolean(entries["cancel"].value, f"cancel of {what}")
    cancel = bool(cancel_flag)
    skill: str | None = None
    if "skill" in entries:
        value = entries["skill"].value
        skill = r.name(value, f"skill of {what}")
        if skill is not None and skill not in skills:
            r.error(value, f"unknown skill '{skill}' in {what}", did_you_mean(skill, skills))
        if cancel:
            r.error(
                value,
                f"{what} has both a skill and cancel: true",
                "a cancel intention runs no skill",
            )
    elif "cancel" not in entries and not misspelt:
        r.error(node, f"{what} has no skill", "add 'skill: NAME' or 'cancel: true'")
    elif cancel_flag is False:
        r.error(
            entries["cancel"].value,
            f"{what} has no skill (cancel is false)",
            "add 'skill: NAME' or write 'cancel: true'",
        )
    return IntentionCase(when=frozen_map(when), skill=skill, cancel=cancel, mark=mark)
