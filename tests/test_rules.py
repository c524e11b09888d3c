"""docs/semantics.md rules 1-10, each driven through a small dry script with the ticks derived here.

Timing (see conftest): a gesture first shown on tick g is the candidate from tick g + 2 (3 of
the 5 window frames) and reaches count n on tick g + 2 + n - 1. A skill starts on the
accepting tick; the dry stand-in of a skill with nominal_s 3 (threshold 0.85, warm-up 2 s)
succeeds 77 ticks later (the first n with n/30 >= 2 and n/90 > 0.85). Start ticks are
asserted within one tick of the prediction; end ticks relative to the observed start.
"""

from __future__ import annotations

from itertools import pairwise

import numpy as np
import pytest
from conftest import (
    DryRun,
    Harness,
    accept_tick,
    occupancy_changes,
    spans,
    success_ticks,
    tick_of,
    timeout_ticks,
)

from rhino_bt.compile import CompiledTree, compile_tree
from rhino_bt.nodes.planner import Unserved
from rhino_bt.policies.base import Policy, PolicyFactory, PolicyInput, PolicyOutput
from rhino_bt.robots.h1 import GROUPS, idle_pose
from rhino_bt.runtime.session import run_dry
from rhino_bt.scenario import Scenario, Skill
from rhino_bt.signals import Observation

STABLE, INTERRUPT, CANCEL, COOLDOWN = 20, 30, 20, 30
NOMINAL = 3.0
RUN = success_ticks(NOMINAL)  # 77 ticks from start tick to success
PICK_TIMEOUT_S = 4.0

BASE = f"""
scenario: rules
robot: h1
hands: {{left: [plate], right: [can]}}
initial: {{left: empty, right: empty}}
planner: {{window: 5, stable_frames: {STABLE}, interrupt_frames: {INTERRUPT},
           cancel_frames: {CANCEL}, cooldown_frames: {COOLDOWN}}}
skills:
  pick_can:
    kind: manipulation
    arm: right
    start: {{right: empty}}
    end: {{right: can}}
    reverse: place_can
    timeout_s: {PICK_TIMEOUT_S}
    nominal_s: {NOMINAL}
  place_can:
    kind: manipulation
    arm: right
    start: {{right: can}}
    end: {{right: empty}}
    reverse: pick_can
    nominal_s: {NOMINAL}
  get_plate:
    kind: manipulation
    arm: left
    start: {{left: empty}}
    end: {{left: plate}}
    on_interrupt: return_to_start
    resolvable: false
    nominal_s: {NOMINAL}
  serve:
    kind: manipulation
    arm: left
    start: {{left: plate}}
    nominal_s: {NOMINAL}
  pour:
    kind: manipulation
    arm: left
    start: {{left: empty}}
    on_interrupt: finish
    nominal_s: {NOMINAL}
  stamp:
    kind: manipulation
    arm: left
    start: {{left: empty}}
    on_interrupt: none
    nominal_s: {NOMINAL}
  wave:
    kind: motion
    arm: right
    start: {{right: empty}}
  cheers:
    kind: motion
    arm: right
    start: {{right: can}}
  short_wave:
    kind: motion
    arm: left
    timeout_s: 3
intentions:
  idle: {{skill: idle}}
  pointing_can: {{skill: pick_can}}
  pointing_table: {{skill: place_can}}
  handing_plate: {{skill: get_plate}}
  serving: {{skill: serve}}
  pouring: {{skill: pour}}
  stamping: {{skill: stamp}}
  waving: {{skill: wave}}
  cheering: {{skill: cheers}}
  short_waving: {{skill: short_wave}}
  cancel: {{cancel: true}}
"""


def near(got: int | None, want: int, slack: int = 1) -> bool:
    """Within ``slack`` ticks of the prediction."""
    return got is not None and abs(got - want) <= slack


def run(harness: Harness, timeline: str, duration_s: float, scenario: str = BASE) -> DryRun:
    return harness.run(scenario, timeline, duration_s=duration_s)


# ------------------------------------------------------------------------------ rule 1


def test_accepted_when_count_reaches_stable_frames(harness: Harness) -> None:
    r = run(harness, "  - {t: 1.0, intention: pointing_can, hold_s: 1.0}\n", 6)
    # gesture at tick 30, candidate from tick 32, count 20 at tick 51
    want = accept_tick(1.0, STABLE)
    assert want == 51
    assert r.skills == ["pick_can"]
    pick = r.run_of("pick_can")
    assert near(pick.start_tick, want)
    assert r.at(pick.start_tick)["accepted"] == "pointing_can"
    assert r.at(pick.start_tick)["count"] == STABLE
    assert r.at(pick.start_tick - 1)["accepted"] is None  # count 19: not yet
    # success 77 ticks later: n/30 >= 2.0 s warm-up and n/90 > 0.85
    assert pick.end_tick == pick.start_tick + RUN
    assert pick.result is not None and pick.result.value == "success"
    assert r.summary.final == {"left": "empty", "right": "can"}


def test_gesture_shorter_than_stable_frames_is_not_accepted(harness: Harness) -> None:
    # hold 0.6 s = 18 ticks (30..47): candidate on ticks 32..49, count at most 18 < 20
    r = run(harness, "  - {t: 1.0, intention: pointing_can, hold_s: 0.6}\n", 4)
    assert max(rec["count"] for rec in r.log if rec["candidate"] == "pointing_can") < STABLE
    assert r.skills == []
    assert r.accepted() == []


def test_interrupt_frames_apply_while_a_manipulation_runs(harness: Harness) -> None:
    r = run(
        harness,
        """\
  - {t: 1.0, intention: pointing_can, hold_s: 1.0}
  - {t: 2.0, intention: handing_plate, hold_s: 2.0}
""",
        12,
    )
    # pick_can from tick 51; handing_plate at tick 60, candidate from 62:
    # count 20 at 81 is not enough while pick_can runs; count 30 at tick 91 interrupts
    want = accept_tick(2.0, INTERRUPT)
    assert want == 91
    assert r.skills == ["pick_can", "place_can", "get_plate"]
    assert r.table() == [
        ("pick_can", "target", r.run_of("pick_can").start_tick, r.run_of("pick_can").end_tick, "interrupted"),
        ("place_can", "reverse", r.run_of("place_can").start_tick, r.run_of("place_can").end_tick, "success"),
        ("get_plate", "target", r.run_of("get_plate").start_tick, r.run_of("get_plate").end_tick, "success"),
    ]
    pick, place, get = r.run_of("pick_can"), r.run_of("place_can"), r.run_of("get_plate")
    assert near(pick.start_tick, accept_tick(1.0, STABLE))
    assert near(pick.end_tick, want)
    assert r.at(want - 10)["accepted"] is None  # count 20 under a manipulation: no
    assert place.start_tick == pick.end_tick  # the reverse starts on the interrupting tick
    assert place.end_tick == place.start_tick + RUN
    assert get.start_tick == place.end_tick  # hand-over on the same tick
    assert get.end_tick == get.start_tick + RUN
    assert r.summary.final == {"left": "plate", "right": "empty"}


def test_gesture_between_stable_and_interrupt_frames_does_not_interrupt(harness: Harness) -> None:
    # hold 0.8 s = 24 ticks: count reaches 24 >= 20 but < 30 while pick_can runs
    r = run(
        harness,
        """\
  - {t: 1.0, intention: pointing_can, hold_s: 1.0}
  - {t: 2.0, intention: handing_plate, hold_s: 0.8}
""",
        8,
    )
    assert max(rec["count"] for rec in r.log if rec["candidate"] == "handing_plate") == 24
    assert r.skills == ["pick_can"]
    assert r.summary.last_results == {"pick_can": "success"}


def test_cancel_frames_apply_to_cancel_while_a_manipulation_runs(harness: Harness) -> None:
    # cancel at tick 60 held 24 ticks, candidate from 62: count 20 (cancel_frames) at tick 81
    r = run(
        harness,
        """\
  - {t: 1.0, intention: pointing_can, hold_s: 1.0}
  - {t: 2.0, intention: cancel, hold_s: 0.8}
""",
        10,
    )
    want = accept_tick(2.0, CANCEL)
    assert want == 81
    assert r.skills == ["pick_can", "place_can"]
    pick, place = r.run_of("pick_can"), r.run_of("place_can")
    assert near(pick.end_tick, want)
    assert pick.result is not None and pick.result.value == "interrupted"
    assert place.role.value == "reverse" and place.start_tick == pick.end_tick
    assert place.result is not None and place.result.value == "success"
    assert r.summary.final == {"left": "empty", "right": "empty"}
    assert r.log[-1]["request"] is None


def test_one_acceptance_per_unbroken_run_of_a_candidate(harness: Harness) -> None:
    # pointing_can held 6 s (ticks 30..209): accepted at 51, served at 51 + 77 = 128; the
    # same unbroken run is still the candidate afterwards but is never accepted again
    # (it would plan [place_can, pick_can] from [empty, can])
    r = run(harness, "  - {t: 1.0, intention: pointing_can, hold_s: 6.0}\n", 9)
    assert r.accepted() == [(r.run_of("pick_can").start_tick, "pointing_can")]
    assert near(r.run_of("pick_can").start_tick, accept_tick(1.0, STABLE))
    assert r.skills == ["pick_can"]
    assert r.at(tick_of(6.5))["candidate"] == "pointing_can"


def test_intention_equal_to_current_request_is_never_accepted(harness: Harness) -> None:
    # pick_can runs 51..128 for pointing_can; the human points again at tick 75 for 1.5 s:
    # a new candidate run from tick 77 reaches count 30 at 106 (< 128) but is the request
    r = run(
        harness,
        """\
  - {t: 1.0, intention: pointing_can, hold_s: 1.0}
  - {t: 2.5, intention: pointing_can, hold_s: 1.5}
""",
        6,
    )
    runs = [rec["count"] for rec in r.log if rec["candidate"] == "pointing_can" and rec["tick"] > 80]
    assert max(runs) >= INTERRUPT
    assert r.accepted() == [(r.run_of("pick_can").start_tick, "pointing_can")]
    assert r.table() == [("pick_can", "target", r.run_of("pick_can").start_tick,
                          r.run_of("pick_can").start_tick + RUN, "success")]


# ------------------------------------------------------------------------------ rules 2, 3


def test_intentions_start_skills_the_gesture_may_stop(harness: Harness) -> None:
    # rule 2: the human stops pointing at tick 60; pick_can (51..128) goes on to success
    r = run(harness, "  - {t: 1.0, intention: pointing_can, hold_s: 1.0}\n", 6)
    pick = r.run_of("pick_can")
    assert pick.result is not None and pick.result.value == "success"
    assert pick.end_tick is not None
    during = r.log[pick.start_tick : pick.end_tick]
    assert all(rec["request"] == "pointing_can" and rec["skill"] == "pick_can" for rec in during)
    assert r.at(pick.end_tick - 1)["candidate"] == "idle"
    assert r.log[-1]["request"] is None  # the plan ended: no request


def test_idle_never_interrupts_a_manipulation(harness: Harness) -> None:
    # rule 3: idle is the candidate from tick 62 with count >= 30 (interrupt_frames) well
    # before pick_can ends at 128, and is not accepted
    r = run(harness, "  - {t: 1.0, intention: pointing_can, hold_s: 1.0}\n", 6)
    pick = r.run_of("pick_can")
    idle_counts = [rec["count"] for rec in r.log[pick.start_tick : pick.end_tick] if rec["candidate"] == "idle"]
    assert max(idle_counts) >= INTERRUPT
    assert all(rec["accepted"] != "idle" for rec in r.log)
    assert pick.result is not None and pick.result.value == "success"


def test_idle_pending_while_the_plan_still_holds_a_manipulation(harness: Harness) -> None:
    # cheering needs the can: plan [pick_can, cheers]; the human stops at tick 60; idle is
    # not accepted while the prerequisite runs (rule 3): the request stays cheering
    r = run(harness, "  - {t: 1.0, intention: cheering, hold_s: 1.0}\n", 6)
    pick = r.run_of("pick_can")
    assert pick.role.value == "prerequisite"
    assert all(rec["request"] == "cheering" for rec in r.log[pick.start_tick : pick.end_tick])
    assert all(rec["accepted"] != "idle" for rec in r.log[: pick.end_tick])


def test_accepting_idle_ends_a_motion_and_clears_the_request(harness: Harness) -> None:
    # waving at tick 30 for 2 s: wave from 51; idle from tick 90, candidate from 92,
    # count 20 at tick 111: wave ends, request cleared
    r = run(harness, "  - {t: 1.0, intention: waving, hold_s: 2.0}\n", 5)
    wave = r.run_of("wave")
    assert near(wave.start_tick, accept_tick(1.0, STABLE))
    assert near(wave.end_tick, accept_tick(3.0, STABLE))  # idle "gesture" from t = 3.0
    assert wave.result is not None and wave.result.value == "ended"
    assert (wave.end_tick, "idle") in r.accepted()
    assert r.at(wave.end_tick)["request"] is None
    assert r.at(wave.end_tick)["skill"] == "idle"


def test_motion_has_no_timeout_unless_written(harness: Harness) -> None:
    # wave (no timeout_s) mirrored for 25 s: ends with the gesture, at tick 26*30 + 2 + 19
    r = run(harness, "  - {t: 1.0, intention: waving, hold_s: 25.0}\n", 27)
    wave = r.run_of("wave")
    assert wave.result is not None and wave.result.value == "ended"
    assert near(wave.end_tick, accept_tick(26.0, STABLE))
    # short_wave has timeout_s: 3 written: 90 ticks after its start
    r = run(harness, "  - {t: 1.0, intention: short_waving, hold_s: 10.0}\n", 6)
    short = r.run_of("short_wave")
    assert short.result is not None and short.result.value == "timeout"
    assert short.end_tick == short.start_tick + timeout_ticks(3.0)


# ------------------------------------------------------------------------------ rule 4


def test_cancel_reverses_a_running_manipulation(harness: Harness) -> None:
    # covered in detail by test_cancel_frames...; here: the request is dropped at once and
    # the reverse's success restores the start occupancy
    r = run(
        harness,
        """\
  - {t: 1.0, intention: pointing_can, hold_s: 1.0}
  - {t: 2.0, intention: cancel, hold_s: 1.0}
""",
        10,
    )
    pick, place = r.run_of("pick_can"), r.run_of("place_can")
    assert near(pick.end_tick, accept_tick(2.0, CANCEL))
    assert r.at(pick.end_tick)["request"] is None
    assert place.end_tick == place.start_tick + RUN
    assert occupancy_changes(r.log) == []  # [empty, empty] throughout
    assert r.at(place.end_tick + 1)["skill"] == "idle"


def test_cancel_ends_a_running_motion(harness: Harness) -> None:
    # waving 30..74 -> wave from 51; cancel from tick 75, candidate from 77, count 20 at 96
    r = run(
        harness,
        """\
  - {t: 1.0, intention: waving, hold_s: 1.5}
  - {t: 2.5, intention: cancel, hold_s: 1.0}
""",
        5,
    )
    wave = r.run_of("wave")
    assert r.skills == ["wave"]
    assert wave.result is not None and wave.result.value == "ended"
    assert near(wave.end_tick, accept_tick(2.5, STABLE))
    assert (wave.end_tick, "cancel") in r.accepted()
    assert r.at(wave.end_tick)["skill"] == "idle"


def test_cancel_drops_the_plan(harness: Harness) -> None:
    # cheering: plan [pick_can, cheers]; cancel at tick 60, accepted at 81 (cancel_frames):
    # the prerequisite is reversed and cheers never starts
    r = run(
        harness,
        """\
  - {t: 1.0, intention: cheering, hold_s: 1.0}
  - {t: 2.0, intention: cancel, hold_s: 1.0}
""",
        10,
    )
    assert r.skills == ["pick_can", "place_can"]
    assert near(r.run_of("pick_can").end_tick, accept_tick(2.0, CANCEL))
    # the log's plan keeps [pick_can, cheers] while the reverse runs (the owner is still the
    # old request); it is empty once the reverse hands over
    place = r.run_of("place_can")
    assert r.at(place.end_tick)["plan"] == [] and r.at(place.end_tick)["request"] is None
    assert r.summary.final == {"left": "empty", "right": "empty"}


# ------------------------------------------------------------------------------ rule 5, 6


def test_an_interruption_is_not_itself_interrupted(harness: Harness) -> None:
    # handing_plate interrupts pick_can at 91; place_can reverses 91..168. waving from tick
    # 105 (count 30 at 136, during the reverse) replaces the pending request: the reverse
    # goes on, then wave (not get_plate) starts on the reverse's end tick
    r = run(
        harness,
        """\
  - {t: 1.0, intention: pointing_can, hold_s: 1.0}
  - {t: 2.0, intention: handing_plate, hold_s: 2.0}
  - {t: 3.5, intention: waving, hold_s: 4.0}
""",
        10,
    )
    assert r.skills == ["pick_can", "place_can", "wave"]
    place, wave = r.run_of("place_can"), r.run_of("wave")
    assert (accept_tick(3.5, INTERRUPT), "waving") in r.accepted() or any(
        near(t, accept_tick(3.5, INTERRUPT)) and j == "waving" for t, j in r.accepted()
    )
    assert place.result is not None and place.result.value == "success"
    assert place.end_tick == place.start_tick + RUN
    assert wave.start_tick == place.end_tick
    assert near(wave.end_tick, accept_tick(7.5, STABLE))


def test_return_to_start_drives_back_to_the_saved_pose(harness: Harness) -> None:
    # get_plate (on_interrupt: return_to_start) from 51; pointing_can at tick 60 held 2 s
    # interrupts it at 91; the return leaves the occupancy unchanged, drives the left arm
    # back toward the pose measured when get_plate started; then pick_can starts on its end tick
    r = run(
        harness,
        """\
  - {t: 1.0, intention: handing_plate, hold_s: 1.0}
  - {t: 2.0, intention: pointing_can, hold_s: 2.0}
""",
        10,
    )
    assert r.skills == ["get_plate", "pick_can"]  # return-to-start is not listed
    get = r.run_of("get_plate")
    back = [x for x in r.runs if x.role.value == "return_to_start"]
    assert len(back) == 1 and back[0].skill == "get_plate"
    ret = back[0]
    assert ret.end_tick is not None and get.end_tick is not None
    assert near(get.end_tick, accept_tick(2.0, INTERRUPT))
    assert get.result is not None and get.result.value == "interrupted"
    assert ret.start_tick == get.end_tick and ret.result is not None and ret.result.value == "success"
    assert r.run_of("pick_can").start_tick == ret.end_tick
    arm = GROUPS["left_arm"].slice
    start_pose = r.measured[get.start_tick]
    # the arm moved away during get_plate; every return command gets closer to the saved pose
    distance = [float(np.abs(r.commands[k].q[arm] - start_pose[arm]).max())
                for k in range(ret.start_tick, ret.end_tick)]
    assert distance[0] > 0.1
    assert all(b < a for a, b in pairwise(distance))
    for k in range(ret.start_tick, ret.end_tick):
        assert r.at(k)["role"] == "return_to_start" and r.at(k)["skill"] == "get_plate"
        assert r.commands[k].source == "get_plate"
    # occupancy unchanged by the interruption and the return; pick_can's success changes it
    changes = occupancy_changes(r.log)
    assert changes == [(r.run_of("pick_can").end_tick, {"left": "empty", "right": "can"})]


class _OwnReturn:
    """A factory's own return policy (not the stand-in's class): it holds the goal it is told."""

    def __init__(self) -> None:
        self.goals: list[np.ndarray | None] = []

    def set_goal(self, pose: np.ndarray | None) -> None:
        self.goals.append(None if pose is None else pose.copy())

    def reset(self, skill: Skill, observation: Observation, start_pose: np.ndarray) -> None:
        self._from = start_pose.copy()

    def step(self, inputs: PolicyInput) -> PolicyOutput:
        goal = self.goals[-1]
        assert goal is not None
        done = float(np.abs(inputs.observation.robot.q - goal).max()) < 1e-3
        return PolicyOutput(goal.copy(), 1.0 if done else 0.5)


class _OwnReturns:
    def __init__(self, inner: PolicyFactory) -> None:
        self.inner = inner
        self.made: list[_OwnReturn] = []

    def policy_for(self, skill: Skill) -> Policy:
        return self.inner.policy_for(skill)

    def return_policy(self, skill: Skill) -> _OwnReturn:
        self.made.append(_OwnReturn())
        return self.made[-1]


def test_any_factorys_return_policy_is_told_the_saved_pose(harness: Harness) -> None:
    # the undo's goal went only to the stand-in's ReturnToStartPolicy (an isinstance check): a
    # factory's own return policy was never told where to go
    factories: list[_OwnReturns] = []

    def build(scenario: Scenario, policies: PolicyFactory) -> CompiledTree:
        factories.append(_OwnReturns(policies))
        return compile_tree(scenario, factories[-1])

    script = harness.script(BASE, "  - {t: 1.0, intention: handing_plate, hold_s: 1.0}\n"
                                  "  - {t: 2.0, intention: pointing_can, hold_s: 2.0}\n", duration_s=10)
    summary = run_dry(script, build=build)
    get = next(r for r in summary.runs if r.skill == "get_plate" and r.role.value != "return_to_start")
    back = next(r for r in summary.runs if r.role.value == "return_to_start")
    assert get.result is not None and get.result.value == "interrupted"
    goals = [g for policy in factories[-1].made for g in policy.goals]
    assert len(goals) == 1 and goals[0] is not None
    assert get.start_pose is not None and np.array_equal(goals[0], get.start_pose)  # expected: the saved pose
    assert back.result is not None and back.result.value == "success"


def test_return_to_start_then_idle_reaches_the_saved_pose(harness: Harness) -> None:
    # get_plate from 51, cancelled at 81 (cancel_frames): return to start, then idle
    r = run(
        harness,
        """\
  - {t: 1.0, intention: handing_plate, hold_s: 1.0}
  - {t: 2.0, intention: cancel, hold_s: 1.0}
""",
        6,
    )
    assert r.skills == ["get_plate"]
    ret = next(x for x in r.runs if x.role.value == "return_to_start")
    assert ret.end_tick is not None
    start_pose = r.measured[r.run_of("get_plate").start_tick]
    assert np.allclose(r.measured[ret.end_tick + 1], start_pose, atol=1e-9)
    assert r.summary.final == {"left": "empty", "right": "empty"}


def test_return_to_start_reaches_the_saved_pose_before_the_next_skill(harness: Harness) -> None:
    r = run(
        harness,
        """\
  - {t: 1.0, intention: handing_plate, hold_s: 1.0}
  - {t: 2.0, intention: pointing_can, hold_s: 2.0}
""",
        10,
    )
    arm = GROUPS["left_arm"].slice
    start_pose = r.measured[r.run_of("get_plate").start_tick]
    pick = r.run_of("pick_can")
    assert pick.end_tick is not None
    # pick_can moves the right arm only: the left arm should rest at the saved pose
    assert np.allclose(r.measured[pick.start_tick + 10][arm], start_pose[arm], atol=1e-6)


def test_finish_completes_the_skill_then_serves_the_new_intention(harness: Harness) -> None:
    # pour (on_interrupt: finish) 51..128; pointing_can accepted at 91 (count 30) waits;
    # pick_can starts on pour's end tick
    r = run(
        harness,
        """\
  - {t: 1.0, intention: pouring, hold_s: 1.0}
  - {t: 2.0, intention: pointing_can, hold_s: 2.0}
""",
        10,
    )
    assert r.skills == ["pour", "pick_can"]
    pour, pick = r.run_of("pour"), r.run_of("pick_can")
    assert pour.result is not None and pour.result.value == "success"
    assert pour.end_tick == pour.start_tick + RUN
    assert any(near(t, accept_tick(2.0, INTERRUPT)) and j == "pointing_can" for t, j in r.accepted())
    assert pick.start_tick == pour.end_tick
    assert r.summary.final == {"left": "empty", "right": "can"}


def test_none_completes_the_skill_and_drops_the_new_intention(harness: Harness) -> None:
    # stamp (on_interrupt: none) 51..128; pointing_can at count 30 (tick 91) is dropped
    r = run(
        harness,
        """\
  - {t: 1.0, intention: stamping, hold_s: 1.0}
  - {t: 2.0, intention: pointing_can, hold_s: 2.0}
""",
        10,
    )
    assert r.skills == ["stamp"]
    stamp = r.run_of("stamp")
    assert stamp.result is not None and stamp.result.value == "success"
    assert stamp.end_tick == stamp.start_tick + RUN
    dropped = [x for x in r.summary.refusals if x.intention == "pointing_can"]
    assert len(dropped) == 1 and near(dropped[0].tick, accept_tick(2.0, INTERRUPT))
    assert dropped[0].kind is Unserved.DROPPED and "on_interrupt: none" in dropped[0].reason
    assert r.summary.refused == []  # a drop is no refusal for lack of a path
    assert r.summary.final == {"left": "empty", "right": "empty"}


def test_cancel_under_none_lets_the_skill_complete(harness: Harness) -> None:
    # rule 4 -> rule 6 'none': stamp 51..128 completes; the cancel (accepted at 81) is dropped
    r = run(
        harness,
        """\
  - {t: 1.0, intention: stamping, hold_s: 1.0}
  - {t: 2.0, intention: cancel, hold_s: 1.0}
""",
        8,
    )
    stamp = r.run_of("stamp")
    assert r.skills == ["stamp"]  # (was ['stamp', 'stamp']: interrupted at 81, rerun 82..159)
    assert stamp.result is not None and stamp.result.value == "success"
    assert stamp.end_tick == stamp.start_tick + RUN


def test_reverse_restores_start_occupancy_and_state_whatever_its_start(harness: Harness) -> None:
    scenario = """
scenario: tidy
robot: h1
hands: {left: [], right: [book]}
state: {lamp: [on, off]}
initial: {left: empty, right: empty, lamp: off}
skills:
  tidy:
    kind: manipulation
    start: {right: empty}
    requires: {lamp: off}
    end: {right: book}
    effects: {lamp: on}
    reverse: untidy
    nominal_s: 3
  untidy:
    kind: manipulation
    start: {right: book}
    requires: {lamp: on}
    end: {right: empty}
    effects: {lamp: off}
    reverse: tidy
    nominal_s: 3
intentions:
  idle: {skill: idle}
  tidying: {skill: tidy}
  cancel: {cancel: true}
"""
    # tidy from 51, cancel accepted at 81 (cancel_frames); untidy runs although its start
    # ([-, book], lamp on) does not hold, and its success restores [empty, empty] lamp off
    r = harness.run(
        scenario,
        """\
  - {t: 1.0, intention: tidying, hold_s: 1.0}
  - {t: 2.0, intention: cancel, hold_s: 1.0}
""",
        duration_s=8,
    )
    assert r.skills == ["tidy", "untidy"]
    untidy = r.run_of("untidy")
    assert untidy.role.value == "reverse" and untidy.result is not None
    assert untidy.result.value == "success"
    assert untidy.end_tick == untidy.start_tick + RUN
    assert r.summary.final == {"left": "empty", "right": "empty", "lamp": "off"}
    assert occupancy_changes(r.log) == []


# ------------------------------------------------------------------------------ rule 7

LAMP = """
scenario: reading
robot: h1
hands: {left: [], right: [book]}
state: {lamp: [on, off]}
initial: {left: empty, right: empty, lamp: off}
skills:
  read_book:
    kind: manipulation
    start: {left: empty, right: book}
    requires: {lamp: on}
    nominal_s: 3
  pick_book:
    kind: manipulation
    start: {right: empty}
    end: {right: book}
    nominal_s: 3
  switch_on:
    kind: manipulation
    start: {right: empty}
    requires: {lamp: off}
    effects: {lamp: on}
    nominal_s: 2.5
  lit_book_from_human:
    kind: manipulation
    start: {right: empty}
    end: {right: book}
    effects: {lamp: on}
    resolvable: false
    nominal_s: 0.5
intentions:
  idle: {skill: idle}
  reading: {skill: read_book}
"""


def test_resolver_chains_prerequisites_through_world_state(harness: Harness) -> None:
    # read_book needs [empty, book] and lamp on. switch_on needs an empty right hand, so it
    # must come before pick_book (names alone would put pick_book first); the cheaper
    # lit_book_from_human is not resolvable. Ticks: accepted at 51; switch_on (nominal 2.5)
    # succeeds 64 ticks later (n >= 60, n/75 > 0.85) at 115; pick_book 77 later at 192;
    # read_book 77 later at 269
    r = harness.run(LAMP, "  - {t: 1.0, intention: reading, hold_s: 1.0}\n", duration_s=10)
    assert r.skills == ["switch_on", "pick_book", "read_book"]
    on, pick, read = r.run_of("switch_on"), r.run_of("pick_book"), r.run_of("read_book")
    assert [x.role.value for x in (on, pick, read)] == ["prerequisite", "prerequisite", "target"]
    assert near(on.start_tick, 51)
    assert on.end_tick == on.start_tick + success_ticks(2.5) == on.start_tick + 64
    assert pick.start_tick == on.end_tick and pick.end_tick == pick.start_tick + RUN
    assert read.start_tick == pick.end_tick and read.end_tick == read.start_tick + RUN
    assert r.summary.last_results == {"switch_on": "success", "pick_book": "success", "read_book": "success"}
    assert r.summary.final == {"left": "empty", "right": "book", "lamp": "on"}
    assert r.at(on.start_tick)["plan"] == ["switch_on", "pick_book", "read_book"]
    # state changes on the success ticks only (the log line is written after the tick)
    assert [t for t, _ in occupancy_changes(r.log)] == [on.end_tick, pick.end_tick]


TIES = """
scenario: ties
robot: h1
hands: {left: [], right: [can, cup]}
initial: {left: empty, right: empty}
skills:
  use_can:
    kind: manipulation
    start: {right: can}
    nominal_s: 3
%s
intentions:
  idle: {skill: idle}
  using: {skill: use_can}
"""

NAME_TIE = """\
  b_fetch: {kind: manipulation, start: {right: empty}, end: {right: can}, nominal_s: 2}
  a_fetch: {kind: manipulation, start: {right: empty}, end: {right: can}, nominal_s: 2}
"""

LENGTH_TIE = """\
  a_half: {kind: manipulation, start: {right: empty}, end: {right: cup}, nominal_s: 2}
  a_swap: {kind: manipulation, start: {right: cup}, end: {right: can}, nominal_s: 2}
  z_direct: {kind: manipulation, start: {right: empty}, end: {right: can}, nominal_s: 4}
"""


@pytest.mark.parametrize(
    ("skills", "chosen"),
    [
        (NAME_TIE, "a_fetch"),  # equal cost, equal length: the smaller name, not declaration order
        (LENGTH_TIE, "z_direct"),  # 4 = 2 + 2: fewer skills first, although 'a_half' < 'z_direct'
    ],
    ids=["names", "fewer_skills"],
)
def test_cost_ties_are_resolved_deterministically(harness: Harness, skills: str, chosen: str) -> None:
    timeline = "  - {t: 1.0, intention: using, hold_s: 1.0}\n"
    first = harness.run(TIES % skills, timeline, duration_s=8)
    second = harness.run(TIES % skills, timeline, duration_s=8)
    assert first.skills == second.skills == [chosen, "use_can"]
    assert first.table() == second.table()


def test_refused_when_no_path_exists_while_idle(harness: Harness) -> None:
    # serve needs a plate, which only get_plate (not resolvable) brings: refused at tick 51
    r = run(harness, "  - {t: 1.0, intention: serving, hold_s: 1.0}\n", 4)
    assert r.skills == []
    assert r.summary.refused == ["serving"]
    assert near(r.summary.refusals[0].tick, accept_tick(1.0, STABLE))
    assert "no path" in r.summary.refusals[0].reason
    assert all(rec["request"] is None and rec["skill"] == "idle" for rec in r.log)
    assert r.accepted() == []


def test_refusal_leaves_the_running_skill_and_occupancy_alone(harness: Harness) -> None:
    # pick_can 51..128; serving at tick 60 reaches count 30 at 91 and is refused there:
    # pick_can goes on to success at 128, the request stays pointing_can
    r = run(
        harness,
        """\
  - {t: 1.0, intention: pointing_can, hold_s: 1.0}
  - {t: 2.0, intention: serving, hold_s: 1.5}
""",
        6,
    )
    refusal = r.summary.refusals[0]
    assert r.summary.refused == ["serving"]
    assert near(refusal.tick, accept_tick(2.0, INTERRUPT))
    pick = r.run_of("pick_can")
    assert r.table() == [("pick_can", "target", pick.start_tick, pick.start_tick + RUN, "success")]
    assert r.at(refusal.tick)["request"] == "pointing_can"
    assert r.at(refusal.tick)["skill"] == "pick_can"
    assert occupancy_changes(r.log) == [(pick.end_tick, {"left": "empty", "right": "can"})]


# ------------------------------------------------------------------------------ cooldown


def test_gesture_during_cooldown_is_accepted_when_it_ends(harness: Harness) -> None:
    # pick_can 51..128; cooldown on ticks 129..158; pointing_table at tick 120, candidate
    # from 122, count 20 at 141 (inside the cooldown) -> accepted on tick 159
    r = run(
        harness,
        """\
  - {t: 1.0, intention: pointing_can, hold_s: 1.0}
  - {t: 4.0, intention: pointing_table, hold_s: 2.0}
""",
        10,
    )
    pick, place = r.run_of("pick_can"), r.run_of("place_can")
    assert pick.end_tick is not None
    assert accept_tick(4.0, STABLE) == 141 < pick.end_tick + COOLDOWN
    assert near(place.start_tick, pick.end_tick + COOLDOWN + 1)
    assert all(rec["accepted"] is None for rec in r.log[pick.end_tick : place.start_tick])
    assert r.skills == ["pick_can", "place_can"]


# ------------------------------------------------------------------------------ rule 8


def test_prerequisite_timeout_drops_the_rest_of_its_plan(harness: Harness) -> None:
    # plan [pick_can, cheers]; pick_can forced to time out: ends 4 s = 120 ticks after its
    # start (51 + 120 = 171); cheers never starts, occupancy unchanged, request cleared
    r = harness.run(
        BASE,
        """\
  - {t: 0.0, outcome: {skill: pick_can, result: timeout}}
  - {t: 1.0, intention: cheering, hold_s: 1.0}
""",
        duration_s=8,
    )
    pick = r.run_of("pick_can")
    assert r.skills == ["pick_can"]
    assert pick.result is not None and pick.result.value == "timeout"
    assert pick.end_tick == pick.start_tick + timeout_ticks(PICK_TIMEOUT_S)
    assert r.summary.final == {"left": "empty", "right": "empty"}
    assert r.at(pick.end_tick)["request"] is None and r.at(pick.end_tick)["plan"] == []


def test_motion_after_prerequisites_ends_at_once_when_gesture_stopped(harness: Harness) -> None:
    # cheering for 1 s: pick_can 51..128, then cheers starts and ends on tick 128 (idle has
    # been the candidate since tick 62, count >= 20)
    r = run(harness, "  - {t: 1.0, intention: cheering, hold_s: 1.0}\n", 6)
    pick, cheers = r.run_of("pick_can"), r.run_of("cheers")
    assert r.skills == ["pick_can", "cheers"]
    assert cheers.start_tick == pick.end_tick == pick.start_tick + RUN
    assert cheers.end_tick == cheers.start_tick
    assert cheers.result is not None and cheers.result.value == "ended"


def test_motion_after_prerequisites_mirrors_an_ongoing_gesture(harness: Harness) -> None:
    # cheering for 5 s (ticks 30..179): cheers from 128 until idle (from tick 180,
    # candidate from 182) has count 20, on tick 201
    r = run(harness, "  - {t: 1.0, intention: cheering, hold_s: 5.0}\n", 9)
    cheers = r.run_of("cheers")
    assert cheers.start_tick == r.run_of("pick_can").end_tick
    assert near(cheers.end_tick, accept_tick(6.0, STABLE))


# ------------------------------------------------------------------------------ rule 9


def test_idle_pose_fits_what_the_hands_hold(harness: Harness) -> None:
    r = run(harness, "  - {t: 1.0, intention: pointing_can, hold_s: 1.0}\n", 6)
    end = r.run_of("pick_can").end_tick
    assert end is not None
    before, after = r.commands[10], r.commands[end + 5]
    assert before.source == "idle" and after.source == "idle"
    right = GROUPS["right_hand"].slice
    left = GROUPS["left_hand"].slice
    assert np.allclose(before.q, idle_pose({"left": "empty", "right": "empty"}))
    assert np.allclose(after.q, idle_pose({"left": "empty", "right": "can"}))
    assert np.all(before.q[right] == 0.0)  # open
    assert np.all(after.q[right] > 0.0)  # closed on the can
    assert np.all(after.q[left] == 0.0)  # the empty left hand stays open


# ------------------------------------------------------------------------------ rule 10


def paused_span(r: DryRun) -> tuple[int, int]:
    found = list(spans(r.log, "paused", True))
    assert len(found) == 1, found
    return found[0]


def test_safety_pause_freezes_elapsed_and_holds_the_onset_pose(harness: Harness) -> None:
    # pick_can from 51 (would end at 128). A hand is near on ticks 60..89: unsafe from 60;
    # clear from 90, safe again after 5 clear ticks, on tick 94: paused on 60..93 (34 ticks),
    # so pick_can ends 34 ticks later, at 162
    r = run(
        harness,
        """\
  - {t: 1.0, intention: pointing_can, hold_s: 1.0}
  - {t: 2.0, hand_near_s: 1.0}
""",
        8,
    )
    first, last = paused_span(r)
    assert (first, last) == (tick_of(2.0), tick_of(3.0) + 5 - 2)  # (60, 93)
    pause = last - first + 1
    assert r.summary.paused_ticks == pause == 34
    pick = r.run_of("pick_can")
    assert pick.end_tick == pick.start_tick + RUN + pause
    onset = r.measured[first]
    for k in range(first, last + 1):
        rec = r.at(k)
        assert rec["unsafe"] and rec["hold"] and rec["command"] == "safety"
        assert np.array_equal(r.commands[k].q, onset)
        assert np.allclose(r.measured[k], onset)
    assert not r.at(last + 1)["paused"] and r.at(last + 1)["command"] == "pick_can"


def test_safety_pause_freezes_the_timeout(harness: Harness) -> None:
    # pick_can forced to time out: 120 ticks after start, plus the 34 paused ticks
    r = run(
        harness,
        """\
  - {t: 0.0, outcome: {skill: pick_can, result: timeout}}
  - {t: 1.0, intention: pointing_can, hold_s: 1.0}
  - {t: 2.0, hand_near_s: 1.0}
""",
        9,
    )
    first, last = paused_span(r)
    pick = r.run_of("pick_can")
    assert pick.result is not None and pick.result.value == "timeout"
    assert pick.end_tick == pick.start_tick + timeout_ticks(PICK_TIMEOUT_S) + (last - first + 1)


def test_perception_loss_is_unsafe_after_timeout_frames_and_resumes(harness: Harness) -> None:
    # no observation on ticks 60..74: missing 1, 2, 3 on 60, 61, 62 -> unsafe from 62;
    # observed again from 75, safe after 5 clear ticks on 79: paused 62..78 (17 ticks)
    r = run(
        harness,
        """\
  - {t: 1.0, intention: pointing_can, hold_s: 1.0}
  - {t: 2.0, perception_lost_s: 0.5}
""",
        7,
    )
    assert not r.at(60)["unsafe"] and not r.at(61)["unsafe"]
    assert r.at(60)["min_dist_m"] is None
    first, last = paused_span(r)
    assert (first, last) == (60 + 3 - 1, 75 + 5 - 1 - 1)  # (62, 78)
    pick = r.run_of("pick_can")
    assert pick.end_tick == pick.start_tick + RUN + (last - first + 1)


def test_short_perception_loss_is_not_unsafe(harness: Harness) -> None:
    # lost on ticks 60 and 61 only (2 < perception_timeout_frames 3)
    r = run(
        harness,
        """\
  - {t: 1.0, intention: pointing_can, hold_s: 1.0}
  - {t: 2.0, perception_lost_s: 0.06}
""",
        6,
    )
    assert r.at(60)["min_dist_m"] is None and r.at(61)["min_dist_m"] is None
    assert not any(rec["unsafe"] for rec in r.log)
    assert r.run_of("pick_can").end_tick == r.run_of("pick_can").start_tick + RUN


def test_intentions_are_read_during_the_pause(harness: Harness) -> None:
    # hand near on ticks 30..89 (paused 30..93); pointing_can from tick 30 for 3 s reaches
    # count 20 on tick 51, during the pause; accepted on the first safe tick, 94
    r = run(
        harness,
        """\
  - {t: 1.0, hand_near_s: 2.0}
  - {t: 1.0, intention: pointing_can, hold_s: 3.0}
""",
        7,
    )
    first, last = paused_span(r)
    assert (first, last) == (30, 93)
    assert r.at(accept_tick(1.0, STABLE))["count"] == STABLE  # the debouncer ran while paused
    assert r.at(accept_tick(1.0, STABLE))["accepted"] is None
    pick = r.run_of("pick_can")
    assert pick.start_tick == last + 1
    assert r.accepted() == [(last + 1, "pointing_can")]


# ------------------------------------------------------------------------------ rule 5 cases

CASES = BASE.replace(
    "  cancel: {cancel: true}\n",
    """\
  cancel: {cancel: true}
  pointing_there:
    - {when: {right: can}, skill: place_can}
    - {when: {right: empty}, skill: wave}
  resting: {skill: idle}
""",
)


def test_case_is_chosen_from_the_state_the_interruption_leaves(harness: Harness) -> None:
    # pick_can 51..; pointing_there at tick 60 held 2 s, accepted at 91 (count 30): the
    # reverse will leave [empty, empty], so the case is wave (not place_can, although
    # pick_can was about to bring the can)
    r = harness.run(
        CASES,
        """\
  - {t: 1.0, intention: pointing_can, hold_s: 1.0}
  - {t: 2.0, intention: pointing_there, hold_s: 4.0}
""",
        duration_s=10,
    )
    assert r.skills == ["pick_can", "place_can", "wave"]
    assert r.run_of("wave").start_tick == r.run_of("place_can").end_tick


def test_intention_leading_to_idle_ends_a_motion(harness: Harness) -> None:
    # wave from 51; resting from tick 60, candidate from 62, count 20 at 81: wave ends, idle
    r = harness.run(
        CASES,
        """\
  - {t: 1.0, intention: waving, hold_s: 1.0}
  - {t: 2.0, intention: resting, hold_s: 1.5}
""",
        duration_s=5,
    )
    wave = r.run_of("wave")
    assert near(wave.end_tick, accept_tick(2.0, STABLE))
    assert r.at(wave.end_tick)["skill"] == "idle"
