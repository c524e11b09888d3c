"""The plain state machine (Algorithm 1) against the compiled tree: the same runs, tick for tick.

For the demo scripts and small scripts that each exercise one rule (the interruptions
reverse, return_to_start, finish and none, cancel, the safety pause, refusals, forced
outcomes), the tree (``run_dry``) and :class:`~rhino_bt.baseline.AlgorithmOneMachine` must give
the same skill runs (skill, role, start tick, end tick, result), refusals, final state, paused
ticks and per-tick commands.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from rhino_bt import dsl
from rhino_bt.baseline import AlgorithmOneMachine, Mode, run_baseline
from rhino_bt.bench import first_difference, format_table, measure, run_row, timed_run
from rhino_bt.nodes.planner import Role, Unserved
from rhino_bt.policies.standin import DryPolicies
from rhino_bt.robots.h1 import PROFILES
from rhino_bt.runtime.session import run_dry
from rhino_bt.runtime.summary import RunSummary
from rhino_bt.scenario import Script, SkillResult

ROOT = Path(__file__).resolve().parent.parent
DEMOS = [ROOT / "scenarios" / "scripts" / "dining_demo.yaml", ROOT / "scenarios" / "scripts" / "office_demo.yaml"]

# One skill per interruption mode, a context-dependent intention and a skill nothing reaches.
TOY = """\
scenario: toy
robot: h1
rate_hz: 30
hands: {left: [plate], right: [can]}
state: {}
initial: {left: empty, right: empty}
planner: {window: 5, stable_frames: 20, interrupt_frames: 30, cancel_frames: 20, cooldown_frames: 30}
safety: {threshold_m: 0.10, resume_margin_m: 0.02, resume_frames: 5, perception_timeout_frames: 3}
skills:
  pick_can:
    {start: [any, empty], end: ['-', can], reverse: place_can, on_interrupt: reverse, nominal_s: 5.0}
  place_can:
    {start: [any, can], end: ['-', empty], reverse: pick_can, on_interrupt: reverse, nominal_s: 4.0}
  pick_plate:
    {arm: left, start: [empty, any], end: [plate, '-'], on_interrupt: return_to_start,
     resolvable: false, nominal_s: 6.0}
  handover_plate:
    {arm: left, start: [plate, any], end: [empty, '-'], on_interrupt: return_to_start,
     resolvable: false, nominal_s: 4.0}
  give_tissue: {arm: left, start: [empty, any], on_interrupt: finish, resolvable: false, nominal_s: 3.0}
  press_button: {start: [any, empty], on_interrupt: none, resolvable: false, nominal_s: 3.0}
  wave: {kind: motion, start: [any, empty]}
  cheers: {kind: motion, start: [any, can]}
intentions:
  idle: {skill: idle}
  pointing_can: {skill: pick_can}
  pointing_table:
    - {when: {right: can}, skill: place_can}
  pointing_plate: {skill: pick_plate}
  palmup: {skill: handover_plate}
  tissue: {skill: give_tissue}
  button: {skill: press_button}
  waving: {skill: wave}
  cheers: {skill: cheers}
  cancel: {cancel: true}
"""

# name -> (duration_s, timeline lines)
SCRIPTS: dict[str, tuple[float, list[str]]] = {
    "reverse": (
        16,
        [
            "{t: 1.0, intention: pointing_can, hold_s: 1.0}",
            "{t: 3.0, intention: waving, hold_s: 6.0}",  # interrupts pick_can: place_can undoes it
        ],
    ),
    "return_to_start": (
        16,
        [
            "{t: 1.0, intention: pointing_plate, hold_s: 1.0}",
            "{t: 3.0, intention: waving, hold_s: 6.0}",
        ],
    ),
    "finish": (
        16,
        [
            "{t: 1.0, intention: tissue, hold_s: 1.0}",
            "{t: 3.0, intention: waving, hold_s: 8.0}",  # served once give_tissue completes
        ],
    ),
    "none": (
        16,
        [
            "{t: 1.0, intention: button, hold_s: 1.0}",
            "{t: 2.5, intention: waving, hold_s: 1.5}",  # dropped: press_button completes
            "{t: 8.0, intention: waving, hold_s: 2.0}",
        ],
    ),
    "cancel": (
        30,
        [
            "{t: 1.0, intention: pointing_can, hold_s: 1.0}",
            "{t: 3.0, intention: cancel, hold_s: 1.5}",  # a manipulation: undone
            "{t: 12.0, intention: waving, hold_s: 3.0}",
            "{t: 13.5, intention: cancel, hold_s: 1.0}",  # a motion: ends
            "{t: 17.0, intention: tissue, hold_s: 1.0}",
            "{t: 18.5, intention: cancel, hold_s: 1.5}",  # a finish skill: completes
        ],
    ),
    "safety": (
        20,
        [
            "{t: 1.0, intention: pointing_can, hold_s: 1.0}",
            "{t: 2.5, hand_near_s: 1.0}",
            "{t: 5.0, perception_lost_s: 0.5}",
            "{t: 5.2, intention: waving, hold_s: 0.4}",
            "{t: 9.0, intention: pointing_table, hold_s: 1.0}",
            "{t: 9.5, hand_near_s: 2.0}",
        ],
    ),
    "refusal": (
        20,
        [
            "{t: 1.0, intention: pointing_table, hold_s: 1.0}",  # no case matches
            "{t: 4.0, intention: palmup, hold_s: 1.0}",  # no path to a plate in the left hand
            "{t: 7.0, intention: cheers, hold_s: 1.0}",  # prerequisite pick_can, then cheers ends at once
            "{t: 14.0, intention: palmup, hold_s: 1.0}",
        ],
    ),
    "outcomes": (
        30,
        [
            "{t: 0.5, outcome: {skill: pick_can, result: timeout}}",
            "{t: 1.0, intention: cheers, hold_s: 20.0}",  # the prerequisite times out: plan dropped
            "{t: 20.0, outcome: {skill: pick_plate, result: failed}}",
            "{t: 22.0, intention: pointing_plate, hold_s: 1.0}",
        ],
    ),
    # Known tree bugs (see the bench report): the tree differs from Algorithm 1 here.
    "none_cancel": (
        16,
        [
            "{t: 1.0, intention: button, hold_s: 1.0}",
            "{t: 2.5, intention: cancel, hold_s: 1.5}",  # none: press_button should just complete
        ],
    ),
    "reaccept_during_undo": (
        20,
        [
            "{t: 1.0, intention: pointing_can, hold_s: 1.0}",
            "{t: 3.0, intention: waving, hold_s: 1.5}",
            "{t: 5.0, intention: pointing_can, hold_s: 1.0}",  # accepted while place_can undoes
        ],
    ),
}

REGRESSIONS = {
    "none_cancel": "cancel under on_interrupt none once cleared the plan, orphaning the running "
    "leaf, which was interrupted a tick later and restarted",
    "reaccept_during_undo": "a request equal to the undone owner was once dropped after the undo "
    "(owner compared with ==, not identity)",
}


@pytest.fixture(scope="module")
def toy_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A folder holding the toy scenario."""
    folder = tmp_path_factory.mktemp("toy")
    (folder / "toy.yaml").write_text(TOY, encoding="utf-8")
    return folder


def toy_script(folder: Path, name: str) -> Script:
    """The toy script ``name`` against the toy scenario."""
    duration, events = SCRIPTS[name]
    text = f"scenario: toy.yaml\nduration_s: {duration}\ntimeline:\n" + "".join(f"  - {e}\n" for e in events)
    return dsl.parse_script(text, f"{name}.yaml", folder)


def assert_same(script: Script) -> tuple[RunSummary, RunSummary]:
    """Run the tree and the machine on ``script`` and assert identical outputs."""
    tree = run_dry(script)
    machine = run_baseline(script)
    assert [run_row(r) for r in tree.runs] == [run_row(r) for r in machine.runs]
    assert [r.as_dict() for r in tree.refusals] == [r.as_dict() for r in machine.refusals]
    assert dict(tree.final) == dict(machine.final)
    assert tree.paused_ticks == machine.paused_ticks
    return tree, machine


def roles(summary: RunSummary) -> list[tuple[str, str, str | None]]:
    """(skill, role, result) of each run that is not idle."""
    return [(r.skill, r.role.value, r.result and r.result.value) for r in summary.runs if r.role is not Role.IDLE]


@pytest.mark.parametrize("path", DEMOS, ids=lambda p: p.stem)
def test_demo_scripts_identical(path: Path) -> None:
    script = dsl.load_script(path)
    tree, machine = assert_same(script)
    assert script.expect is not None
    assert machine.check(script.expect) == []
    assert tree.paused_ticks > 0


def test_demo_commands_identical_tick_for_tick() -> None:
    script = dsl.load_script(DEMOS[0])
    tree = timed_run(script, "tree")
    machine = timed_run(script, "machine")
    assert len(tree.commands) == tree.summary.ticks
    assert first_difference(tree.summary, machine.summary, tree.commands, machine.commands) is None


@pytest.mark.parametrize(
    ("name", "expected"),
    [
        (
            "reverse",
            [("pick_can", "target", "interrupted"), ("place_can", "reverse", "success"), ("wave", "target", "ended")],
        ),
        (
            "return_to_start",
            [
                ("pick_plate", "target", "interrupted"),
                ("pick_plate", "return_to_start", "success"),
                ("wave", "target", "ended"),
            ],
        ),
        ("finish", [("give_tissue", "target", "success"), ("wave", "target", "ended")]),
        ("none", [("press_button", "target", "success"), ("wave", "target", "ended")]),
        (
            "cancel",
            [
                ("pick_can", "target", "interrupted"),
                ("place_can", "reverse", "success"),
                ("wave", "target", "ended"),
                ("give_tissue", "target", "success"),
            ],
        ),
        ("safety", [("pick_can", "target", "success")]),
        ("refusal", [("pick_can", "prerequisite", "success"), ("cheers", "target", "ended")]),
        ("outcomes", [("pick_can", "prerequisite", "timeout"), ("pick_plate", "target", "failed")]),
    ],
)
def test_rule_scripts_identical(toy_dir: Path, name: str, expected: list[tuple[str, str, str]]) -> None:
    _, machine = assert_same(toy_script(toy_dir, name))
    assert roles(machine) == expected  # the script exercises what it is named after
    if name == "none":
        assert [r.kind for r in machine.refusals] == [Unserved.DROPPED]
    if name == "refusal":
        assert machine.refused == ["pointing_table", "palmup", "palmup"]
    if name == "safety":
        assert machine.paused_ticks > 60


@pytest.mark.parametrize("name", sorted(REGRESSIONS))
def test_former_tree_differences_now_agree(toy_dir: Path, name: str) -> None:
    """Cases where the tree once differed from Algorithm 1 (see REGRESSIONS): now identical."""
    script = toy_script(toy_dir, name)
    machine = run_baseline(script)
    if name == "none_cancel":
        assert roles(machine) == [("press_button", "target", "success")]
    else:
        assert roles(machine)[-1] == ("pick_can", "target", "success")
        assert dict(machine.final)["right"] == "can"
    tree = run_dry(script)
    assert first_difference(tree, machine) is None, REGRESSIONS[name]


def test_machine_modes_and_interface(toy_dir: Path) -> None:
    script = toy_script(toy_dir, "reverse")
    machine = AlgorithmOneMachine(script.scenario, _policies(script))
    assert machine.mode is Mode.STOPPED and not machine.paused
    assert machine.safety.unsafe is False
    summary = run_baseline(script, seconds=5.0)
    assert summary.ticks == 151
    undone = [r for r in summary.runs if r.role is Role.REVERSE]
    assert undone and undone[0].result is None  # still undoing at 5 s
    assert SkillResult.INTERRUPTED in {r.result for r in summary.runs}


def _policies(script: Script) -> DryPolicies:
    return DryPolicies(PROFILES[script.scenario.robot])


def test_bench_measure_and_table(toy_dir: Path, tmp_path: Path) -> None:
    path = tmp_path / "short.yaml"
    path.write_text(
        f"scenario: {toy_dir / 'toy.yaml'}\n"
        + "duration_s: 16\ntimeline:\n"
        + "".join(f"  - {e}\n" for e in SCRIPTS["reverse"][1]),
        encoding="utf-8",
    )
    figures = measure(path, 1, progress=False)
    assert figures.identical and figures.ticks == 481
    assert figures.tree_p50_us > 0 and figures.machine_p50_us > 0 and figures.compile_ms > 0
    table = format_table(figures)
    assert "outputs identical: yes" in table and "tree tick p99" in table
    passed = figures.as_dict()["pass"]
    assert isinstance(passed, dict)
    assert set(passed) == {"tree_tick_p99", "ratio_p50", "ratio_p99", "compile"}


def test_first_difference_reports_a_change() -> None:
    script = dsl.load_script(DEMOS[0])
    a = run_dry(script, seconds=10.0)
    b = run_dry(script, seconds=10.0)
    assert first_difference(a, b) is None
    b.runs[1].end_tick = -1
    found = first_difference(a, b)
    assert found is not None and found.startswith("run 1:")
