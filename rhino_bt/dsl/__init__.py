"""The scenario language: YAML scenarios and scripts in, validated Scenario and Script out.

This package is the only place that knows YAML (README.md, Layout). Every problem in a file is
reported at once, each as ``FILE:LINE:COL: error: message (hint)``; see ``docs/dsl.md``.
"""

from rhino_bt.dsl.api import (
    check_file,
    is_script,
    load,
    load_scenario,
    load_script,
    parse_scenario,
    parse_script,
    validate_command,
)

__all__ = [
    "check_file",
    "is_script",
    "load",
    "load_scenario",
    "load_script",
    "parse_scenario",
    "parse_script",
    "validate_command",
]
