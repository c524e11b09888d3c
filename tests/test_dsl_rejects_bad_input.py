"""Bad input of every kind is refused with FILE:LINE:COL, a hint, exit status 2, no traceback."""

from __future__ import annotations

import io
import time
from pathlib import Path
from textwrap import dedent

import pytest

from rhino_bt.dsl import check_file, load_scenario, parse_scenario, validate_command
from rhino_bt.errors import Diagnostic, ScenarioError, Severity

GOOD = dedent(
    """\
    scenario: demo
    hands: {right: [can]}
    skills:
      pick_can: {start: [any, empty], end: ['-', can]}
    intentions:
      pointing_can: {skill: pick_can}
    """
)


def errors_of(text: str) -> list[Diagnostic]:
    with pytest.raises(ScenarioError) as info:
        parse_scenario(text, "s.yaml")
    return list(info.value.errors)


def one_error(text: str) -> Diagnostic:
    errors = errors_of(text)
    assert len(errors) == 1, [str(e) for e in errors]
    return errors[0]


def where(d: Diagnostic) -> tuple[int, int]:
    return d.mark.line, d.mark.col


def validate(tmp_path: Path, content: str | bytes, name: str = "s.yaml") -> tuple[int, str, str]:
    path = tmp_path / name
    if isinstance(content, bytes):
        path.write_bytes(content)
    else:
        path.write_text(content, encoding="utf-8")
    out, err = io.StringIO(), io.StringIO()
    code = validate_command([str(path)], out, err)
    assert "Traceback" not in err.getvalue() + out.getvalue()
    return code, out.getvalue(), err.getvalue()


def test_good_file_validates_with_ok_line(tmp_path: Path) -> None:
    code, out, err = validate(tmp_path, GOOD)
    assert code == 0
    assert err == ""
    assert out == f"{tmp_path / 's.yaml'}: ok (scenario demo: 2 skills, 2 intentions)\n"


def test_malformed_yaml_reports_problem_mark(tmp_path: Path) -> None:
    code, _, err = validate(tmp_path, "scenario: demo\nskills: {pick: [1, 2}\n")
    assert code == 2
    assert err.startswith(f"{tmp_path / 's.yaml'}:2:21: error: invalid YAML")


def test_malformed_yaml_unclosed_quote() -> None:
    d = one_error("scenario: 'demo\n")
    assert "invalid YAML" in d.message
    assert d.mark.line >= 1


def test_tab_in_indentation_says_use_spaces(tmp_path: Path) -> None:
    code, _, err = validate(tmp_path, "scenario: demo\nskills:\n\tpick_can: {}\n")
    assert code == 2
    assert ":3:1: error: tab character in indentation" in err
    assert "spaces" in err


def test_empty_file(tmp_path: Path) -> None:
    code, _, err = validate(tmp_path, "")
    assert code == 2
    assert f"{tmp_path / 's.yaml'}:1:1: error: empty file" in err


def test_comments_only_is_empty() -> None:
    assert one_error("# nothing here\n").message == "empty file"


def test_list_at_top_level() -> None:
    d = one_error("- scenario: demo\n")
    assert where(d) == (1, 1)
    assert "expected a map at the top" in d.message and "a list" in d.message


def test_scalar_at_top_level() -> None:
    d = one_error("just words\n")
    assert "expected a map at the top" in d.message


def test_nul_bytes_are_binary(tmp_path: Path) -> None:
    code, _, err = validate(tmp_path, b"scenario: demo\nx\x00\x01\x02")
    assert code == 2
    assert ":2:2: error: NUL byte" in err


def test_invalid_utf8(tmp_path: Path) -> None:
    code, _, err = validate(tmp_path, b"scenario: demo\ntitle: caf\xe9\n")
    assert code == 2
    assert ":2:11: error: invalid UTF-8 byte 0xe9" in err


def test_binary_garbage(tmp_path: Path) -> None:
    code, _, err = validate(tmp_path, bytes(range(1, 256)) * 4)
    assert code == 2
    assert "error:" in err


def test_control_character() -> None:
    d = one_error("scenario: demo\ntitle: a\x07b\n")
    assert where(d) == (2, 9)
    assert "not allowed" in d.message


def test_duplicate_top_level_key_names_first_line() -> None:
    d = one_error("scenario: demo\ntitle: a\ntitle: b\n")
    assert where(d) == (3, 1)
    assert d.message == "duplicate key 'title' in the scenario"
    assert "first given at line 2" in d.hint


def test_duplicate_nested_key() -> None:
    text = GOOD.replace("[any, empty]", "[any, empty], arm: left, arm: right")
    d = one_error(text)
    assert where(d) == (4, 46)
    assert "duplicate key 'arm'" in d.message


def test_duplicate_skill_name() -> None:
    text = GOOD + "skills:\n  x: {}\n"
    d = one_error(text)
    assert where(d) == (7, 1)


def test_alias_bomb_rejected_fast(tmp_path: Path) -> None:
    lines = ["a0: &a0 [x, x, x, x, x, x, x, x, x]"]
    for i in range(1, 30):
        prev = f"*a{i - 1}"
        lines.append(f"a{i}: &a{i} [{', '.join([prev] * 9)}]")
    bomb = "scenario: demo\n" + "\n".join(lines) + "\n"
    started = time.perf_counter()
    code, _, err = validate(tmp_path, bomb)
    assert time.perf_counter() - started < 1.0
    assert code == 2
    assert ":2:5: error: anchor '&a0' is not supported" in err


def test_alias_rejected() -> None:
    d = errors_of("scenario: demo\ntitle: *x\n")[0]
    assert where(d) == (2, 8)
    assert "alias" in d.message


def test_deep_nesting_rejected_fast() -> None:
    started = time.perf_counter()
    d = one_error("scenario: demo\ntitle: " + "[" * 100_000 + "]" * 100_000 + "\n")
    assert time.perf_counter() - started < 1.0
    assert "nesting deeper" in d.message


def test_file_too_big(tmp_path: Path) -> None:
    code, _, err = validate(tmp_path, "scenario: demo\n" + "# x\n" * 300_000)
    assert code == 2
    assert "larger than" in err


def test_text_too_big() -> None:
    assert "larger than" in one_error("a: b\n" * 300_000).message


def test_missing_file() -> None:
    out, err = io.StringIO(), io.StringIO()
    assert validate_command(["no/such/file.yaml"], out, err) == 2
    assert err.getvalue() == "no/such/file.yaml: error: no such file\n"
    assert out.getvalue() == ""


def test_directory_as_file(tmp_path: Path) -> None:
    out, err = io.StringIO(), io.StringIO()
    assert validate_command([str(tmp_path)], out, err) == 2
    assert err.getvalue().startswith(f"{tmp_path}: error: is a directory")


def test_load_scenario_missing_file_raises_scenario_error() -> None:
    with pytest.raises(ScenarioError) as info:
        load_scenario("no/such/file.yaml")
    assert str(info.value) == "no/such/file.yaml: error: no such file"


def test_check_file_never_raises(tmp_path: Path) -> None:
    (tmp_path / "b.yaml").write_bytes(b"\xff\xfe\x00garbage")
    assert check_file(tmp_path / "b.yaml")[0].severity is Severity.ERROR
    assert check_file(tmp_path / "missing.yaml")[0].message == "no such file"


def test_unknown_top_key_did_you_mean() -> None:
    d = one_error(GOOD + "intentons: {}\n")
    assert where(d) == (7, 1)
    assert d.message == "unknown key 'intentons' in the scenario"
    assert d.hint == "did you mean 'intentions'?"


def test_unknown_skill_key_did_you_mean() -> None:
    d = one_error(GOOD.replace("end: ['-', can]", "end: ['-', can], nominal: 3"))
    assert where(d) == (4, 52)
    assert d.hint == "did you mean 'nominal_s'?"
    assert str(d) == ("s.yaml:4:52: error: unknown key 'nominal' in skill 'pick_can' (did you mean 'nominal_s'?)")


def test_missing_scenario_id() -> None:
    d = one_error("title: x\n")
    assert "missing key 'scenario'" in d.message


@pytest.mark.parametrize(
    ("fragment", "message"),
    [
        ("rate_hz: fast", "expected a number for rate_hz, found 'fast'"),
        ("rate_hz: true", "expected a number for rate_hz, found 'true'"),
        ("rate_hz: '30'", "expected a number for rate_hz, found '30'"),
        ("rate_hz: [30]", "expected a single value for rate_hz, found a list"),
        ("rate_hz: .inf", "expected a number for rate_hz, found '.inf'"),
        ("planner: {window: 2.5}", "expected a whole number for planner.window, found '2.5'"),
        ("planner: {window: yes}", "expected a whole number for planner.window, found 'yes'"),
        ("planner: [5]", "expected a map for planner, found a list"),
        ("hands: {right: can}", "expected a list for hands.right, found 'can'"),
        ("title: {a: b}", "expected a single value for title, found a map"),
    ],
)
def test_wrong_types(fragment: str, message: str) -> None:
    d = one_error(f"scenario: demo\n{fragment}\n")
    assert d.message == message
    assert d.mark.line == 2


@pytest.mark.parametrize(
    ("fragment", "message"),
    [
        ("rate_hz: 0", "rate_hz must be in (0, 1000], found 0"),
        ("rate_hz: 1000.5", "rate_hz must be in (0, 1000], found 1000.5"),
        ("rate_hz: -3", "rate_hz must be in (0, 1000], found -3"),
        ("planner: {window: 0}", "planner.window must be at least 1, found 0"),
        ("planner: {stable_frames: 0}", "planner.stable_frames must be at least 1, found 0"),
        ("planner: {interrupt_frames: 0}", "planner.interrupt_frames must be at least 1, found 0"),
        ("planner: {cancel_frames: -1}", "planner.cancel_frames must be at least 1, found -1"),
        ("planner: {cooldown_frames: -1}", "planner.cooldown_frames must be at least 0, found -1"),
        ("safety: {threshold_m: 0}", "safety.threshold_m must be > 0, found 0"),
        ("safety: {resume_margin_m: -0.1}", "safety.resume_margin_m must be >= 0, found -0.1"),
        ("safety: {resume_frames: 0}", "safety.resume_frames must be at least 1, found 0"),
        (
            "safety: {perception_timeout_frames: 0}",
            "safety.perception_timeout_frames must be at least 1, found 0",
        ),
        (
            "skills: {s: {success: {threshold: 1.5}}}",
            "success.threshold of skill 's' must be in (0, 1], found 1.5",
        ),
        (
            "skills: {s: {success: {threshold: 0}}}",
            "success.threshold of skill 's' must be in (0, 1], found 0",
        ),
        (
            "skills: {s: {success: {warmup_s: -1}}}",
            "success.warmup_s of skill 's' must be >= 0, found -1",
        ),
        ("skills: {s: {nominal_s: 0}}", "nominal_s of skill 's' must be > 0, found 0"),
        ("skills: {s: {timeout_s: 0}}", "timeout_s of skill 's' must be > 0, found 0"),
    ],
)
def test_values_out_of_range(fragment: str, message: str) -> None:
    d = one_error(f"scenario: demo\n{fragment}\n")
    assert d.message == message
    assert d.mark.line == 2


def test_zero_cooldown_is_allowed() -> None:
    s = parse_scenario("scenario: demo\nplanner: {cooldown_frames: 0}\n")
    assert s.planner.cooldown_frames == 0


@pytest.mark.parametrize("word", ["yes", "on", "1", "'true'"])
def test_booleans_are_true_or_false(word: str) -> None:
    d = one_error(f"scenario: demo\nskills:\n  s: {{resolvable: {word}}}\n")
    assert d.message.startswith("expected true or false for resolvable of skill 's'")
    assert "true or false" in d.hint


@pytest.mark.parametrize("bad", ["Dining", "9lives", "dining-room", "dîner"])
def test_scenario_id_pattern(bad: str) -> None:
    d = one_error(f"scenario: {bad}\n")
    assert d.message == f"invalid scenario id '{bad}'"
    assert where(d) == (1, 11)


@pytest.mark.parametrize("bad", ["PickCan", "pick-can", "2pick"])
def test_skill_and_intention_name_pattern(bad: str) -> None:
    d = one_error(f"scenario: demo\nskills:\n  {bad}: {{}}\n")
    assert d.message == f"invalid skill name '{bad}'"
    assert where(d) == (3, 3)
    d = one_error(f"scenario: demo\nintentions:\n  {bad}: {{skill: idle}}\n")
    assert d.message == f"invalid intention name '{bad}'"


def test_every_problem_reported_at_once(tmp_path: Path) -> None:
    text = dedent(
        """\
        scenario: Demo
        rate_hz: 0
        hands: {right: [can]}
        skills:
          pick_can: {start: [any, empty], end: ['-', cna], nominal_s: -1, kind: manipulaton}
        intentions:
          pointing_can: {skill: pick_cna}
          waving: {}
        colour: red
        """
    )
    code, _, err = validate(tmp_path, text)
    assert code == 2
    lines = err.splitlines()
    assert len(lines) == 8
    name = tmp_path / "s.yaml"
    assert lines[0] == (
        f"{name}:1:11: error: invalid scenario id 'Demo' "
        "(a name is lower-case letters, digits and '_', starting with a letter)"
    )
    assert lines[1] == f"{name}:2:10: error: rate_hz must be in (0, 1000], found 0"
    assert lines[2].startswith(f"{name}:5:46: error: the right hand may not hold 'cna'")
    assert "did you mean 'can'?" in lines[2]
    assert lines[3].startswith(f"{name}:5:63: error: nominal_s of skill 'pick_can' must be > 0")
    assert "did you mean 'manipulation'?" in lines[4]
    assert lines[5].startswith(f"{name}:7:25: error: unknown skill 'pick_cna'")
    assert "(did you mean 'pick_can'?)" in lines[5]
    assert lines[6].startswith(f"{name}:8:11: error: intention 'waving' has no skill")
    assert lines[7].startswith(f"{name}:9:1: error: unknown key 'colour'")


def test_validate_several_files_status_is_worst(tmp_path: Path) -> None:
    (tmp_path / "good.yaml").write_text(GOOD)
    (tmp_path / "bad.yaml").write_text("scenario: 7up\n")
    out, err = io.StringIO(), io.StringIO()
    code = validate_command([str(tmp_path / "good.yaml"), str(tmp_path / "bad.yaml")], out, err)
    assert code == 2
    assert "good.yaml: ok" in out.getvalue()
    assert "bad.yaml:1:11: error:" in err.getvalue()


def test_no_files_given() -> None:
    assert validate_command([], io.StringIO(), io.StringIO()) == 2


def test_keys_must_be_names() -> None:
    d = one_error("scenario: demo\n[a, b]: c\n")
    assert where(d) == (2, 1)
    assert "must be a name" in d.message


def test_overlong_numbers_are_refused_not_crashed() -> None:
    d = one_error("scenario: demo\nplanner: {window: " + "9" * 5000 + "}\n")
    assert d.message.startswith("expected a whole number for planner.window")
    d = one_error("scenario: demo\nrate_hz: 1e999\n")
    assert d.message == "expected a finite number for rate_hz, found '1e999'"


def test_several_documents() -> None:
    d = one_error("scenario: demo\n---\nscenario: other\n")
    assert (d.mark.line, d.mark.col) == (2, 1)
    assert d.message == "more than one YAML document"


def test_error_flood_is_capped_and_fast() -> None:
    text = "scenario: demo\n" + "".join(f"key{i}: v\n" for i in range(20_000))
    started = time.perf_counter()
    with pytest.raises(ScenarioError) as info:
        parse_scenario(text)
    assert time.perf_counter() - started < 2.0
    assert len(info.value.diagnostics) == 101
    assert info.value.diagnostics[-1].message == "too many errors: 19900 more not shown"


def test_unreadable_path_names() -> None:
    assert check_file("bad\0name.yaml")[0].severity is Severity.ERROR
    assert check_file("x" * 5000 + ".yaml")[0].severity is Severity.ERROR
