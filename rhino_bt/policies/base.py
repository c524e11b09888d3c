"""The Policy protocol: what a skill leaf asks for joint targets and progress every tick.

A policy runs one skill. The leaf calls ``reset()`` when the skill starts and ``step()`` on
every tick it runs; the policy answers with joint targets for the whole robot and, when it has
one, a progress value in [0, 1] that the leaf compares with the skill's success threshold
(ACT's learned success head, a scripted expert's phase, the timed stand-in's clock).

- Policies know skills and observations, never the tree.
- A policy that cannot go on raises :class:`PolicyFailure`; the leaf fails the skill
  (occupancy unchanged) and the robot holds. Any other exception, and targets that are not
  finite, are treated the same way by the leaf.

**Checkpoints.** Learned policies (:data:`LEARNED_POLICY_TYPES`) load weights from the file that
the scenario's ``policy: {checkpoint: ...}`` names, relative to the scenario file's folder. A
policy factory that loads them says so with ``checkpoint_types`` (:class:`LoadsCheckpoints`);
:func:`rhino_bt.compile.compile_tree` then calls :func:`verify_checkpoints` before building any
node, so a missing or corrupt file is a :class:`~rhino_bt.errors.ScenarioError` naming the
scenario's ``checkpoint:`` line, before the run starts, not a crash in the middle of a skill.
Factories that need no weights (``--dry``'s timed stand-ins, ``--sim``'s stand-ins and scripted
experts) check nothing, so the demos run without any checkpoint on disk.

torch is not a dependency of rhino-bt, so the check reads the file's format without loading
it: a PyTorch ``torch.save`` archive (a zip file with a ``data.pkl`` record, whose CRC is
checked), a legacy PyTorch pickle (its magic-number header), or a safetensors file (its JSON
header). Whether the tensors inside fit the policy is for the loader to say.
"""

from __future__ import annotations

import json
import struct
import zipfile
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Protocol, runtime_checkable

import numpy as np

from rhino_bt.errors import Diagnostic, ScenarioError
from rhino_bt.scenario import Scenario, Skill
from rhino_bt.signals import Observation

LEARNED_POLICY_TYPES: frozenset[str] = frozenset({"act", "diffusion"})
"""The policy types whose weights come from a checkpoint file."""

_LEGACY_TORCH_HEADER = b"\x80\x02\x8a\x0al\xfc\x9cF\xf9 j\xa8P\x19"
"""A legacy ``torch.save`` file starts with its magic number, pickled with protocol 2."""


class PolicyFailure(RuntimeError):
    """A policy cannot produce a command: the skill fails."""


@dataclass(frozen=True)
class PolicyInput:
    """What a policy sees on one tick.

    Args:
        observation: the backend's reading.
        elapsed_s: time the skill has run, pauses excluded.
        occupancy: what each hand holds and the world-state values now.
    """

    observation: Observation
    elapsed_s: float
    occupancy: Mapping[str, str]


@dataclass(frozen=True)
class PolicyOutput:
    """A policy's answer for one tick.

    Args:
        q: joint targets for the whole robot, in the profile's order.
        progress: how far the skill is, in [0, 1], or None when the policy cannot tell.
        phase: what the policy is doing now, in a word (a scripted expert's phase, ``lift``),
            for the tick log; None when it does not say.
    """

    q: np.ndarray
    progress: float | None
    phase: str | None = None


class Policy(Protocol):
    """Runs one skill."""

    def reset(self, skill: Skill, observation: Observation, start_pose: np.ndarray) -> None:
        """The skill starts now from ``start_pose``."""
        ...

    def step(self, inputs: PolicyInput) -> PolicyOutput:
        """Joint targets and progress for this tick.

        Raises:
            PolicyFailure: when the policy cannot go on.
        """
        ...


class ReturnPolicy(Policy, Protocol):
    """The undo of a skill that has no reverse (rule 6): back to the pose saved when it started.

    The interrupt hands it that pose through :meth:`set_goal` before :meth:`Policy.reset`.
    """

    def set_goal(self, pose: np.ndarray | None) -> None:
        """Where the return goes: the joints saved when the interrupted skill started (None: none
        was saved, the return holds the pose it starts from)."""
        ...


class PolicyFactory(Protocol):
    """Makes the policy of each skill when the tree is compiled."""

    def policy_for(self, skill: Skill) -> Policy:
        """The policy that runs ``skill`` (forward or as a reverse)."""
        ...

    def return_policy(self, skill: Skill) -> ReturnPolicy:
        """The policy that drives back to the pose saved when ``skill`` started."""
        ...


@runtime_checkable
class LoadsCheckpoints(Protocol):
    """A policy factory whose policies load weights: their checkpoints are verified first."""

    checkpoint_types: frozenset[str]
    """The policy types it loads from checkpoints (e.g. :data:`LEARNED_POLICY_TYPES`)."""


def checkpoint_path(scenario: Scenario, skill: Skill) -> Path | None:
    """Where a skill's checkpoint is: relative to the scenario file's folder, or None.

    Args:
        scenario: the scenario (its ``source`` locates relative paths).
        skill: the skill.

    Returns:
        The path, or None when the policy names no checkpoint.
    """
    if skill.policy.checkpoint is None:
        return None
    path = Path(skill.policy.checkpoint).expanduser()
    return path if path.is_absolute() else Path(scenario.source).parent / path


def checkpoint_format_problem(path: Path) -> str | None:
    """What is wrong with a checkpoint file, or None when it looks loadable.

    Args:
        path: the file.

    Returns:
        A short description of the problem (missing, unreadable, empty, truncated, not a
        known format), or None.
    """
    if not path.exists():
        return f"checkpoint {path} does not exist"
    if not path.is_file():
        return f"checkpoint {path} is not a file"
    try:
        with path.open("rb") as file:
            head = file.read(16)
    except OSError as error:
        return f"checkpoint {path} cannot be read: {error.strerror or error}"
    if not head:
        return f"checkpoint {path} is empty"
    if head.startswith(b"PK"):
        return _zip_problem(path)
    if head.startswith(_LEGACY_TORCH_HEADER):
        return None
    return _safetensors_problem(path, head)


def _zip_problem(path: Path) -> str | None:
    try:
        with zipfile.ZipFile(path) as archive:
            records = [n for n in archive.namelist() if n == "data.pkl" or n.endswith("/data.pkl")]
            if not records:
                return f"checkpoint {path} is a zip file without a data.pkl record (not a torch.save archive)"
            archive.read(records[0])  # reading checks the record's CRC
    except (zipfile.BadZipFile, OSError, EOFError) as error:
        return f"checkpoint {path} is corrupt: {error}"
    return None


def _safetensors_problem(path: Path, head: bytes) -> str | None:
    unknown = f"checkpoint {path} is not a PyTorch checkpoint or a safetensors file"
    if len(head) < 9:
        return unknown
    (size,) = struct.unpack("<Q", head[:8])
    if head[8:9] != b"{" or size > path.stat().st_size - 8:
        return unknown
    with path.open("rb") as file:
        file.seek(8)
        try:
            json.loads(file.read(size))
        except (ValueError, UnicodeDecodeError):
            return f"checkpoint {path} is corrupt: its safetensors header is not valid JSON"
    return None


def verify_checkpoints(scenario: Scenario, types: Iterable[str] = LEARNED_POLICY_TYPES,
                       skills: Iterable[str] | None = None) -> None:
    """Check the checkpoint of every skill whose policy type is in ``types``, all at once.

    Args:
        scenario: the scenario.
        types: the policy types that load checkpoints.
        skills: only these skills (None: every skill).

    Raises:
        ScenarioError: one diagnostic per missing, unreadable or corrupt checkpoint (and per
            learned policy that names none), each at the scenario line that names it.
    """
    wanted = set(types)
    named = None if skills is None else set(skills)
    problems: list[Diagnostic] = []
    for skill in scenario.skills.values():
        if skill.policy.type not in wanted or (named is not None and skill.name not in named):
            continue
        path = checkpoint_path(scenario, skill)
        if path is None:
            problems.append(
                Diagnostic(
                    skill.policy.mark,
                    f"the {skill.policy.type} policy of skill '{skill.name}' names no checkpoint",
                    "add checkpoint: PATH to its policy (relative to the scenario file)",
                )
            )
            continue
        problem = checkpoint_format_problem(path)
        if problem is not None:
            mark = skill.marks.get("policy.checkpoint", skill.policy.mark)
            problems.append(
                Diagnostic(
                    mark,
                    f"{problem} (skill '{skill.name}')",
                    "train the policy or fix the path; --dry and --sim run without checkpoints",
                )
            )
    if problems:
        raise ScenarioError(problems)
