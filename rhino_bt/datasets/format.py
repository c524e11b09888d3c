"""The on-disk format of rhino-bt's datasets: one HDF5 file per episode, one manifest per directory.

A dataset is a directory that ``rhino-bt record`` fills and ``rhino-bt train`` reads::

    DIR/
      manifest.json          what made it, how it splits, every file's sha256
      record.json            the recording's arguments (a resumed recording must match them)
      episodes/
        pick_can/ep_000000.h5 ...   (skills: one folder per skill)
        ep_000000.h5 ...             (intention, motions)

**An episode file** holds ``N`` frames at the scenario's rate (30 Hz). Its arrays are named as
LeRobot names them where LeRobot has a name (``observation.state``, ``observation.images.<view>``,
``action``, ``timestamp``, ``frame_index``) and plainly for the rest; the file's attributes
(:class:`EpisodeMeta`) say what the episode is. Every array has ``N`` rows:

- ``timestamp`` (N,) float32: seconds since the episode's first frame;
- ``frame_index`` (N,) int32;
- ``observation.state`` (N, J) float32: the measured joint positions (rad, the robot profile's
  order: the names are the ``joint_names`` attribute);
- ``observation.velocity`` (N, J) float32: the measured joint speeds (rad/s);
- ``action`` (N, J) float32: the joint targets written that tick, after the command filter;
- ``observation.images.<view>`` (N, H, W, 3) uint8 RGB, at the model's resolution (no video to
  decode when training), one HDF5 chunk per frame; ``observation.depth.<view>`` (N, H, W)
  uint16 millimetres where recorded;
- ``observation.human.features`` (N, 67) float32 and ``observation.human.valid`` (N,) bool: the
  human as the robot perceived it (noise, dropouts and latency included; zeros where not valid);
- ``observation.human.hand_points`` (N, 10, 3) float32, robot base frame;
- ``observation.occupancy`` (N, V) int8: each scenario variable's value as an index into its
  value list (the ``occupancy_values`` attribute);
- skills: ``success`` (N,) uint8, the paper's success label: 1 on the frames of a successful
  episode at which the skill's success check holds (the done state held 25 ticks after its
  end among them, :mod:`rhino_bt.record.skills`), else 0;
- skills: ``offer`` (N,) int8, the simulation's stand-in for what a person sees of a hand-over
  (the robot holding an object out, still: ``World.offer``) as an index into the
  ``extra.offer_objects`` attribute, -1 for none; replays say it again, policies never read it;
- intention: ``label`` (N,) int16, the intention the human shows (an index into the
  ``classes`` attribute), from the script itself, never from the perceived features.

Arrays are gzip-compressed (level 4, byte shuffle). Files are written to a temporary name and
renamed when complete, so a file that exists is whole; the same recording twice gives the same
bytes (h5py stores no times).

**Seeds kept apart.** People seeds below :data:`TRAIN_PEOPLE_BELOW` and layout seeds below
:data:`TRAIN_LAYOUTS_BELOW` are for training and validation; higher seeds are the evaluation's,
never recorded for training. :func:`split_of` says where an episode belongs: validation for the
people :data:`VALIDATION_PEOPLE` or the layouts :data:`VALIDATION_LAYOUTS`, test above the line,
train otherwise.
"""

from __future__ import annotations

import hashlib
import json
import os
import subprocess
from collections.abc import Iterator, Mapping, Sequence
from contextlib import contextmanager
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from rhino_bt.errors import RhinoError

FORMAT_VERSION = 1
"""The version of this format; readers refuse other versions."""
MANIFEST = "manifest.json"
"""The manifest's file name in a dataset directory."""
RECORD_ARGS = "record.json"
"""The recording's arguments' file name in a dataset directory."""
EPISODES = "episodes"
"""The folder of the episode files."""

TRAIN_PEOPLE_BELOW = 50
"""People seeds below this are for training and validation; the others are the evaluation's."""
TRAIN_LAYOUTS_BELOW = 1000
"""Layout seeds below this are for training and validation; the others are the evaluation's."""
VALIDATION_PEOPLE = range(45, 50)
"""The people whose episodes are the validation split."""
VALIDATION_LAYOUTS = range(900, 1000)
"""The layouts whose episodes are the validation split."""
SPLITS = ("train", "validation", "test")

_COMPRESSION = {"compression": "gzip", "compression_opts": 4, "shuffle": True}


class DatasetError(RhinoError):
    """A dataset is not what its manifest says, or not what the command needs."""


def split_of(layout: int, person: int) -> str:
    """The split of an episode of ``layout`` and ``person`` (module docstring).

    Args:
        layout: the layout seed.
        person: the person seed.

    Returns:
        ``train``, ``validation`` or ``test``.
    """
    if person >= TRAIN_PEOPLE_BELOW or layout >= TRAIN_LAYOUTS_BELOW:
        return "test"
    if person in VALIDATION_PEOPLE or layout in VALIDATION_LAYOUTS:
        return "validation"
    return "train"


@dataclass(frozen=True)
class EpisodeMeta:
    """What an episode is: the attributes of its file.

    Args:
        kind: ``skill``, ``intention`` or ``motion``.
        scenario: the scenario's id.
        index: the episode's number in its recording.
        layout: the layout seed.
        person: the person seed.
        ood: the out-of-distribution world.
        perturb: the perturbation seed (0: none).
        fps: frames per second.
        frames: N.
        skill: the skill (skills and motions), or "".
        outcome: how it ended: ``success``, ``failed``, ``timeout``, ``interrupted``, or "" where
            nothing ends (intention).
        success: the skill's success check held at the end (False for interrupted episodes).
        interrupted_at_s: when the forward skill was interrupted (s from the first frame), or -1.
        reverse_of: for a reverse skill's episode after an interruption, the interrupted skill.
        joint_names: the robot joints of ``observation.state`` and ``action``.
        occupancy_variables: the columns of ``observation.occupancy``.
        occupancy_values: each variable's values, in index order.
        classes: the intention classes of ``label`` (intention), else empty.
        views: the camera views as recorded (name -> its CameraSpec as a dict).
        extra: anything else the recorder wants kept (JSON-able).
    """

    kind: str
    scenario: str
    index: int
    layout: int
    person: int
    ood: bool
    perturb: int
    fps: float
    frames: int
    skill: str = ""
    outcome: str = ""
    success: bool = False
    interrupted_at_s: float = -1.0
    reverse_of: str = ""
    joint_names: tuple[str, ...] = ()
    occupancy_variables: tuple[str, ...] = ()
    occupancy_values: tuple[tuple[str, ...], ...] = ()
    classes: tuple[str, ...] = ()
    views: Mapping[str, Mapping[str, Any]] = field(default_factory=dict)
    extra: Mapping[str, Any] = field(default_factory=dict)

    @property
    def split(self) -> str:
        """The split the episode belongs to (:func:`split_of`)."""
        return split_of(self.layout, self.person)

    def to_json(self) -> str:
        """The attributes as one JSON text (sorted keys: the same episode, the same bytes)."""
        return json.dumps(asdict(self), sort_keys=True)

    @classmethod
    def from_json(cls, text: str) -> EpisodeMeta:
        """The inverse of :meth:`to_json`."""
        raw = json.loads(text)
        for key in ("joint_names", "occupancy_variables", "classes"):
            raw[key] = tuple(raw.get(key, ()))
        raw["occupancy_values"] = tuple(tuple(v) for v in raw.get("occupancy_values", ()))
        return cls(**raw)


def write_episode(path: Path, meta: EpisodeMeta, arrays: Mapping[str, np.ndarray]) -> str:
    """Write one episode file, whole or not at all.

    Args:
        path: the file to write (its folder is made).
        meta: the episode's attributes (``frames`` must be every array's length).
        arrays: name -> array (module docstring for the names).

    Returns:
        The file's sha256 (hex).

    Raises:
        ValueError: when an array's length is not ``meta.frames``.
    """
    for name, array in arrays.items():
        if len(array) != meta.frames:
            raise ValueError(f"{name}: {len(array)} rows for an episode of {meta.frames} frames")
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".part")
    with h5py.File(tmp, "w", track_order=True) as f:
        f.attrs["format_version"] = FORMAT_VERSION
        f.attrs["meta"] = meta.to_json()
        for name in sorted(arrays):
            array = np.ascontiguousarray(arrays[name])
            chunks = (1, *array.shape[1:]) if array.ndim >= 3 and array.size else None
            f.create_dataset(name, data=array, chunks=chunks, **_COMPRESSION if array.size else {})
    os.replace(tmp, path)
    return sha256_file(path)


@dataclass
class Episode:
    """An open episode file: its attributes and its arrays (read on access).

    Args:
        path: the file.
        meta: its attributes.
        file: the open HDF5 file.
    """

    path: Path
    meta: EpisodeMeta
    file: h5py.File

    def __getitem__(self, name: str) -> np.ndarray:
        """The whole array ``name``."""
        out: np.ndarray = self.file[name][()]
        return out

    def names(self) -> list[str]:
        """The arrays' names."""
        return list(self.file.keys())

    def shape(self, name: str) -> tuple[int, ...]:
        """The shape of array ``name`` (nothing read)."""
        return tuple(self.file[name].shape)


@contextmanager
def open_episode(path: Path) -> Iterator[Episode]:
    """Open an episode file for reading.

    Raises:
        DatasetError: when the file is not an episode of this format version.
    """
    try:
        f = h5py.File(path, "r")
    except OSError as exc:
        raise DatasetError(f"{path}: not a readable HDF5 file ({exc}); record it again") from exc
    with f:
        version = f.attrs.get("format_version")
        if version != FORMAT_VERSION or "meta" not in f.attrs:
            raise DatasetError(f"{path}: format version {version}, this rhino-bt reads {FORMAT_VERSION}")
        yield Episode(path, EpisodeMeta.from_json(str(f.attrs["meta"])), f)


def sha256_file(path: Path) -> str:
    """The sha256 of a file's bytes (hex)."""
    digest = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def source_commit() -> str:
    """The rhino-bt commit that runs (``+dirty`` when the work tree has changes), or ``unknown``."""
    root = Path(__file__).resolve().parent.parent.parent
    try:
        head = subprocess.run(
            ["git", "-C", str(root), "rev-parse", "HEAD"], capture_output=True, text=True, check=True, timeout=10
        ).stdout.strip()
        dirty = subprocess.run(
            ["git", "-C", str(root), "status", "--porcelain", "--untracked-files=no"],
            capture_output=True, text=True, check=True, timeout=10,
        ).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return "unknown"
    return head + ("+dirty" if dirty else "")


@dataclass(frozen=True)
class FileEntry:
    """One episode file as the manifest lists it.

    Args:
        path: relative to the dataset directory.
        sha256: the file's sha256.
        frames: its frame count.
        split: ``train``, ``validation`` or ``test``.
        layout, person: its seeds.
        ood: out of distribution.
        skill: its skill ("" for intention).
        outcome: how it ended.
    """

    path: str
    sha256: str
    frames: int
    split: str
    layout: int
    person: int
    ood: bool
    skill: str = ""
    outcome: str = ""


@dataclass
class Manifest:
    """A dataset directory's manifest (``manifest.json``).

    Args:
        kind: ``skills``, ``intention`` or ``motions``.
        scenario: the scenario file as given to ``record``.
        scenario_sha256: the scenario file's sha256 when it was recorded.
        commit: the rhino-bt commit that recorded it (:func:`source_commit`).
        command: the recording's arguments.
        files: every episode file, in recording order.
        format_version: :data:`FORMAT_VERSION`.
    """

    kind: str
    scenario: str
    scenario_sha256: str
    commit: str
    command: Mapping[str, Any]
    files: list[FileEntry] = field(default_factory=list)
    format_version: int = FORMAT_VERSION

    @property
    def seeds(self) -> dict[str, list[int]]:
        """The layout and people seeds the dataset holds, sorted."""
        return {
            "layouts": sorted({f.layout for f in self.files}),
            "people": sorted({f.person for f in self.files}),
        }

    @property
    def split(self) -> dict[str, list[str]]:
        """Each split's files."""
        return {name: [f.path for f in self.files if f.split == name] for name in SPLITS}

    def save(self, directory: Path) -> None:
        """Write ``manifest.json`` (sorted keys, whole or not at all)."""
        body = {
            "format_version": self.format_version,
            "kind": self.kind,
            "scenario": self.scenario,
            "scenario_sha256": self.scenario_sha256,
            "commit": self.commit,
            "command": dict(self.command),
            "seeds": self.seeds,
            "split": self.split,
            "files": [asdict(f) for f in self.files],
        }
        tmp = directory / (MANIFEST + ".part")
        tmp.write_text(json.dumps(body, indent=1, sort_keys=True) + "\n")
        os.replace(tmp, directory / MANIFEST)

    @classmethod
    def load(cls, directory: Path) -> Manifest:
        """Read a dataset directory's manifest.

        Raises:
            DatasetError: when there is none, or it is of another format version.
        """
        path = directory / MANIFEST
        if not path.is_file():
            raise DatasetError(f"{directory}: no {MANIFEST}: not a dataset directory (rhino-bt record makes one)")
        raw = json.loads(path.read_text())
        if raw.get("format_version") != FORMAT_VERSION:
            version = raw.get("format_version")
            raise DatasetError(f"{path}: format version {version}, this rhino-bt reads {FORMAT_VERSION}")
        return cls(
            raw["kind"], raw["scenario"], raw["scenario_sha256"], raw["commit"], raw["command"],
            [FileEntry(**f) for f in raw["files"]],
        )


def seed_violations(files: Sequence[FileEntry]) -> list[str]:
    """The files a training set must not hold: evaluation seeds, or a split that disagrees with
    the seeds (one line each)."""
    out = []
    for f in files:
        if f.split != split_of(f.layout, f.person):
            out.append(f"{f.path}: listed as {f.split}, but layout {f.layout} and person {f.person} make it "
                       f"{split_of(f.layout, f.person)}")
        elif f.split == "test":
            out.append(f"{f.path}: layout {f.layout}, person {f.person}: evaluation seeds (people >= "
                       f"{TRAIN_PEOPLE_BELOW} or layouts >= {TRAIN_LAYOUTS_BELOW}) in a training set")
    return out
