"""The ``rhino-bt`` command line: validate, render, tick, bench, eval, record, dataset.

Each sub-command's ``--help`` teaches by example. Bad input (an invalid scenario, a missing
file) is reported as ``FILE:LINE:COL: error: message (hint)`` with exit status 2 and no
traceback; a failed ``--check`` exits 1; a simulation that diverges (its physics state stops
being finite) stops the run with a message and exit status 3; internal errors keep their
traceback.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import sys
import tempfile
from collections.abc import Sequence
from dataclasses import replace
from pathlib import Path

from rhino_bt import dsl
from rhino_bt.backends.h1_dds import require_cyclonedds
from rhino_bt.bench import bench_command, bench_dds_command, bench_learned_command, bench_sim_command
from rhino_bt.datasets.format import SPLITS, TRAIN_LAYOUTS_BELOW, TRAIN_PEOPLE_BELOW
from rhino_bt.datasets.lerobot import export_lerobot
from rhino_bt.dsl import validate_command
from rhino_bt.errors import RhinoError, ScenarioError
from rhino_bt.eval.demos import eval_demos_command
from rhino_bt.eval.experts import eval_experts_command
from rhino_bt.eval.intention import eval_intention_command, span
from rhino_bt.eval.motion import SAMPLES as MOTION_SAMPLES
from rhino_bt.eval.motion import eval_motion_command, evaluation_splits
from rhino_bt.eval.motion_video import motion_videos
from rhino_bt.eval.rig import MOTION_POLICIES, POLICY_KINDS, SimOptions, run_sim
from rhino_bt.eval.safety import eval_safety_command
from rhino_bt.eval.skills import eval_skills_command
from rhino_bt.eval.support import progress_bar, require_sim, resolve_scenario
from rhino_bt.intent.model.configuration import VARIANTS as INTENTION_VARIANTS
from rhino_bt.intent.model.configuration import TrainingConfig
from rhino_bt.intent.source import INTENTION_SOURCES, default_intention
from rhino_bt.learn.intention import train_intention
from rhino_bt.learn.motion_encoder import EncoderTrainingConfig, train_motion_encoder_command
from rhino_bt.learn.motion_frames import MotionFrames
from rhino_bt.learn.motions import VARIANTS as MOTION_VARIANTS
from rhino_bt.learn.motions import default_training, train_motions_command
from rhino_bt.learn.skills import SkillTrainingConfig, train_skills_command
from rhino_bt.record.check import check_command, info_lines, plot_episode
from rhino_bt.record.intention import record_intention_command
from rhino_bt.record.motions import record_motions_command
from rhino_bt.record.skills import record_skills_command
from rhino_bt.render import render_command
from rhino_bt.robots.h1 import PROFILES
from rhino_bt.runtime.robot_session import dry_run_h1, run_h1
from rhino_bt.runtime.session import run_dry, script_for
from rhino_bt.scenario import Script
from rhino_bt.worlds import WORLD_NAMES

SCRIPTS_DIR = Path(__file__).resolve().parent.parent / "scenarios" / "scripts"
DEMO_SCRIPT = SCRIPTS_DIR / "dining_demo.yaml"

_TICK_EPILOG = """\
examples:
  rhino-bt tick scenarios/scripts/dining_demo.yaml --dry --check
      play the dining demo with timed stand-in policies on a simulated clock, and check
      its expect block (exit 1 when it does not hold)
  rhino-bt tick scenarios/dining.yaml --dry --seconds 10
      tick the bare scenario for 10 s with an idle human
  rhino-bt tick scenarios/dining.yaml --dry --script my_timeline.yaml --log run.jsonl
      play another timeline against the scenario and keep the JSON-lines tick log
  rhino-bt tick --sim
      the dining demo in the MuJoCo simulation (H1 upper body, scripted leader human, the
      learned intention model reading the perceived person, the scripted expert skills),
      headless, as fast as the machine goes; prints the summary
  rhino-bt tick scenarios/scripts/dining_demo.yaml --sim --intention oracle --check
      the same with the script's ground-truth intentions in place of the learned intention
      model (the default of --sim when the scenario names one: intention_model:)
  rhino-bt tick scenarios/scripts/dining_demo.yaml --sim --policies standin --check
      the same with the reach stand-ins: each skill reaches toward its object and back on
      the clock, nothing is grasped
  rhino-bt tick scenarios/scripts/office_demo.yaml --sim --check --video office.mp4
      the office demo in simulation, checked, with a video (head camera | third person)
  rhino-bt tick scenarios/scripts/dining_demo.yaml --sim --layout 3 --person 11 --ood
      another table layout, another simulated person, the out-of-distribution scene
  rhino-bt tick scenarios/scripts/dining_demo.yaml --sim --check --perturb 2
      the demo under perturbation seed 2: object and robot start poses, the human's timing
      and style and the contacts nudged within realistic bands (K = 0: none)
  rhino-bt tick scenarios/scripts/dining_demo.yaml --robot h1 --iface lo --domain 1 --check
      the demo over DDS against `rhino-bt sim-bridge` (or the real H1: --iface eth0, domain 0;
      read docs/robot.md first), timed stand-in policies, in real time
  rhino-bt tick scenarios/dining.yaml --robot h1 --iface eth0 --dry-run
      connect to the robot, print its state, send nothing
"""

_VALIDATE_EPILOG = """\
examples:
  rhino-bt validate scenarios/dining.yaml
  rhino-bt validate scenarios/*.yaml scenarios/scripts/*.yaml
errors are printed as FILE:LINE:COL: error: message (hint); the exit status is 2 when any
file is invalid (warnings alone do not fail).
"""

_RENDER_EPILOG = """\
examples:
  rhino-bt render scenarios/dining.yaml                 # trees/dining.dot
  rhino-bt render scenarios/dining.yaml -o out --format svg
  rhino-bt render scenarios/office.yaml --occupancy     # the occupancy graph instead
  rhino-bt render --all                                 # regenerate everything in trees/
SVG and PNG need Graphviz's `dot` (apt-get install graphviz).
"""

_BENCH_EPILOG = """\
examples:
  rhino-bt bench                 # dining tree vs the plain state machine, compile time
  rhino-bt bench --json out.json # the same figures, saved
  rhino-bt bench --sim           # the simulation against real time, headless and with --video
  rhino-bt bench --dds           # LowCmd -> LowState round trip through sim-bridge on loopback
  rhino-bt bench --learned       # one tick with the intention model and an ACT skill, vs 33.3 ms;
                                 # a generated motion beside its expert
"""


_EVAL_EPILOG = """\
examples:
  rhino-bt eval experts --scenario dining
      every manipulation skill of scenarios/dining.yaml on 40 table layouts (person 0): a table
      skill | success rate | mean time s | n, saved to runs/eval_experts_dining.json
  rhino-bt eval experts --scenario office --layouts 5 --people 2
      a quick look: 5 layouts x 2 simulated people per skill
  rhino-bt eval experts --scenario dining --ood --json ood.json
      the out-of-distribution scenes (other colours, clothing, clutter), saved to ood.json
  rhino-bt eval experts --scenario office --skill pick_book --ood
      one skill only (repeat --skill for several), out of distribution
  rhino-bt eval experts --scenario scenarios/office.yaml --layouts 5
      a scenario file instead of a name (your own, in a simulated world: what the simulation
      lacks for it is listed, exit status 2)
  rhino-bt eval experts --scenario dining --layouts 40 --perturb 1
      every skill under perturbation seed 1 (saved to runs/eval_experts_dining_p1.json)
  rhino-bt eval demos --scenario office --perturb 1-5 --jobs 2
      the office demo's --check for layouts 0..2 x people 0..2 x perturbation seeds 1..5
      (45 whole runs, two at a time): each verdict, the pass rate, runs/eval_demos_office_demo.json
  rhino-bt eval demos --scenario dining --people 50-52 --perturb 0 --intention learned --jobs 2
      the dining demo with the learned intention model on layouts 0..2 and held-out people
      50..52 (--intention oracle: the script's intentions, for comparison)
  rhino-bt eval skills --scenario dining --layouts 20 --people 50-59
      every manipulation skill's ACT on 20 held-out layouts (1000..1019) with held-out people in
      turn, beside the experts on the same episodes: success by the simulation's check, mean
      time, early stops of the success head; runs/eval_skills_dining.json
  rhino-bt eval skills --scenario dining --skill pick_can --policies learned --ood
      one skill, the learned policy only, out of distribution
  rhino-bt eval intention --scenario dining --people 50-59 --jobs 2
      the intention models (the scenario's, its ablation without the human details, the
      one-frame baseline) on ten held-out simulated people, recorded now (2 minutes each):
      mAP, AP per class and per person, the per-tick cost; runs/eval_intention_dining.json
      and the confusion matrix runs/eval_intention_dining_confusion.png
  rhino-bt eval intention --scenario office --data data/office_intention --split validation
      the same on a recording's validation split (people 45..49, layouts 900..999)
  rhino-bt eval motion --scenario dining --people 50-59 --jobs 2
      the interactive-motion model beside the paper's baselines (real clips, zero velocity, w/o
      diffusion, w/o human motion: the files beside the model) by FID, JPE (mm), Diversity and
      MModality on ten held-out people, one episode of each motion each, recorded first into
      runs/motions_heldout_dining_50-59 (kept for the next run); runs/eval_motion_dining.json
  rhino-bt eval motion --scenario dining --data data/dining_motions_heldout --samples 200 --video runs/motions
      the same on a recording (rhino-bt record motions --eval), 200 windows (default: 500), and a
      video of each motion: the person, the expert's reaction, the generated one, side by side
  rhino-bt eval motion --scenario dining --people 50-59 --model full=runs/m.safetensors --model exp=runs/e.safetensors
      another model as Ours (its baselines and motion_encoder.safetensors beside it), and a row "exp"
  rhino-bt eval safety --scenario dining --episodes 200 --plot latency.png
      200 episodes (skills in turn, seeded layouts and people), each run without and with a
      human hand crossing the moving arm's path: per skill the ticks from the threshold
      crossing to the hold and to the arm at rest, the minimum distance, toward-hand ticks,
      success with and without the intrusion; saved to runs/eval_safety_dining.json
the progress bar goes to stderr; the exit status is 0 whatever the success rates.
"""


_RECORD_EPILOG = """\
examples:
  rhino-bt record skills --scenario dining --skill pick_can --episodes 20 --seed 0 --out data/pick_can
      20 expert demonstrations of pick_can, each on its own seeded layout, person and
      perturbation (20 % out of distribution, 10 % interrupted part-way and followed by the
      reverse, place_can): head camera 120 x 160, joints, targets, the success label
  rhino-bt record skills --scenario office --episodes 100 --jobs 2 --out data/office_skills
      100 of every office manipulation skill, two processes; rerun the same command after an
      interruption and it goes on where it stopped
  rhino-bt record skills --scenario dining --skill place_can --episodes 50 --interrupt-share 0.2 --depth --out d
      a fifth interrupted, depth beside colour
  rhino-bt record intention --scenario dining --people 0-39 --minutes 5 --jobs 2 --out data/dining_intention
      40 simulated people, 5 minutes each, showing random chains of every intention (idle,
      transitions, partial gestures), perceived through the tracker's errors, labelled per frame
  rhino-bt record intention --scenario dining --people 50-59 --minutes 2 --eval --out data/dining_heldout
      ten held-out people for rhino-bt eval intention (people 50 and above: evaluation only)
  rhino-bt record motions --scenario dining --episodes 30 --jobs 2 --out data/dining_motions
      30 of each expressive motion (wave, shake hands, cheers, ...): 30 frames of the person's
      gesture before the robot reacts, then the expert's reaction
  rhino-bt record motions --scenario dining --episodes 10 --eval --people 50-59 --out data/dining_motions_heldout
      the held-out set rhino-bt eval motion scores on: people 50..59 in turn, layouts from 1000
the progress bar goes to stderr; the format is docs/datasets.md. Seeds: training data uses
people below 50 and layouts below 1000 (the rest is the evaluation's).
"""

_DATASET_EPILOG = """\
examples:
  rhino-bt dataset info data/pick_can            # what it holds: episodes, outcomes, splits, arrays
  rhino-bt dataset check data/pick_can           # every file against the manifest, 20 replays
  rhino-bt dataset check data/pick_can --replays 0
  rhino-bt dataset info data/pick_can --plot episode.png   # a picture of the first episode
  rhino-bt dataset export data/pick_can --lerobot lerobot/pick_can   # LeRobot v3: parquet and mp4
the exit status of check is 1 when anything is wrong (each problem is listed), else 0.
"""


def _share(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not 0.0 <= value <= 1.0:
        raise argparse.ArgumentTypeError(f"a share is between 0 and 1, not {value}")
    return value


def _add_record(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "record",
        help="record a dataset from the simulation (skills: expert demonstrations; intention: people's gestures)",
        description="Record training data from the simulation, seeded and resumable: expert demonstrations of "
        "the manipulation skills for ACT, people showing the scenario's intentions for the intention "
        "transformer (one HDF5 file per episode, a manifest per directory).",
        epilog=_RECORD_EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument(
        "what", choices=("skills", "intention", "motions"),
        help="skills = expert demonstrations of the manipulation skills; intention = people showing intentions; "
        "motions = a person's expressive gesture and the expert's reaction",
    )
    p.add_argument("--scenario", required=True, metavar="NAME|FILE", help="a name of scenarios/ or a scenario file")
    p.add_argument("--out", required=True, type=Path, metavar="DIR", help="the dataset directory (made, or resumed)")
    p.add_argument("--seed", type=_non_negative, default=0, help="the recording's seed (default: 0)")
    p.add_argument("--jobs", type=int, default=1, metavar="N", help="worker processes (default: 1)")
    p.add_argument(
        "--skill", action="append", metavar="NAME",
        help="skills, motions: this skill only (repeat for several; default: all the simulation can do)",
    )
    p.add_argument(
        "--episodes", type=int, default=20, metavar="N", help="skills, motions: episodes per skill (default: 20)"
    )
    p.add_argument(
        "--ood-share", type=_share, default=0.2, metavar="F",
        help="skills, intention: the share of episodes in the out-of-distribution world (default: 0.2)",
    )
    p.add_argument(
        "--interrupt-share", type=_share, default=0.1, metavar="F",
        help="skills: the share interrupted part-way, then reversed (the paper: 0.01, 0.1, 0.2; default: 0.1)",
    )
    p.add_argument("--no-perturb", action="store_true", help="skills: no perturbations (default: each episode its own)")
    p.add_argument("--depth", action="store_true", help="skills: record the head camera's depth too")
    p.add_argument(
        "--people", type=_seeds, metavar="A-B",
        help="intention, motions --eval: the simulated people's seeds, a range A-B or a list A,B,C "
        "(training: below 50)",
    )
    p.add_argument("--minutes", type=int, default=5, metavar="M", help="intention: minutes per person (default: 5)")
    p.add_argument(
        "--eval", action="store_true",
        help="intention, motions: an evaluation set (people 50 and above, layouts 1000 and above), never for "
        "training",
    )
    p.set_defaults(handler=_cmd_record)


def _add_dataset(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "dataset",
        help="show or check a recorded dataset",
        description="Show what a recorded dataset holds, or check it: every file against its manifest, the "
        "seeds kept apart, and a sample of skill episodes replayed open loop in the simulation.",
        epilog=_DATASET_EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument(
        "what", choices=("info", "check", "export"),
        help="info = a summary; check = verify it; export = write it in LeRobot's v3 layout (--lerobot OUT)",
    )
    p.add_argument("directory", type=Path, metavar="DIR", help="the dataset directory")
    p.add_argument(
        "--replays", type=_non_negative, default=20, metavar="N",
        help="check: skill episodes replayed in the simulation (default: 20; 0: none)",
    )
    p.add_argument("--seed", type=_non_negative, default=0, help="check: which episodes are replayed (default: 0)")
    p.add_argument(
        "--plot", type=Path, metavar="FILE.png",
        help="info: draw one episode (camera views, arm joints and targets, perception, success label)",
    )
    p.add_argument(
        "--episode", metavar="PATH", help="info --plot: the episode, as the manifest lists it (default: the first)"
    )
    p.add_argument(
        "--lerobot", type=Path, metavar="OUT",
        help="export: the LeRobotDataset v3 directory to write (parquet and mp4; needs pyarrow: the lerobot extra)",
    )
    p.set_defaults(handler=_cmd_dataset)


_TRAIN_EPILOG = """\
examples:
  rhino-bt train intention --data data/dining_intention --out models/checkpoints/dining/intention.safetensors
      the paper's intention transformer on a recording (its train split; its validation split
      scored after every epoch); the best epoch's model is written to --out, the training
      curve beside it (intention.curve.png); run the same command again to go on after a stop
  rhino-bt train intention --data data/dining_intention --out runs/no_details.safetensors --variant no_details
      the paper's ablation without the human details (--variant last_frame: a one-frame MLP)
  rhino-bt train intention --data d --out m.safetensors --max-minutes 110
      a piece of at most about 110 minutes; the same command goes on from the last epoch
  torchrun --nproc-per-node 4 -m rhino_bt.cli train intention --data d --out m.safetensors --device cuda
      the same training on 4 GPUs (each process its share of every batch)
  rhino-bt train skills --scenario dining --data data/dining_skills
      an ACT policy for every manipulation skill (and reverse) of the scenario, each into the file
      its policy: {type: act, checkpoint: ...} names, one after the other
  rhino-bt train skills --scenario dining --skill pick_can --data data/dining_skills --max-minutes 110
      one skill, in a piece of about 110 minutes; the same command goes on
  rhino-bt train skills --scenario dining --skill pick_can --data d --size paper --device cuda
      the paper's size (ResNet-18, width 512, 4 + 7 layers), for a GPU
  rhino-bt train motions --scenario dining --data data/dining_motions --out models/checkpoints/dining/motion.safetensors
      the interactive-motion diffusion model of every expressive motion (one model, conditioned on
      the intention): 30 frames of the person and of the robot's arm and hand targets in, the next
      10 frames of targets out; the best epoch by validation loss is written to --out
  rhino-bt train motions --scenario dining --data data/dining_motions --out runs/no_human.safetensors --variant no_human
      the paper's baseline without human motion (--variant no_diffusion: regressing the future)
  rhino-bt train motions --scenario dining --data d --out m.safetensors --size paper --device cuda
      the paper's size (4 layers, batch 512), for a GPU (--size cpu, the default: 2 layers, batch 64)
  rhino-bt train motion-encoder --scenario dining --data d --out models/checkpoints/dining/motion_encoder.safetensors
      the motion encoder rhino-bt eval motion measures FID, Diversity and MModality with: a gesture
      classifier of the robot's 10-frame clips (its penultimate layer is the latent); a minute on a CPU
the progress bar goes to stderr; docs/intention.md and docs/skills.md have the data, the models and
the results.
"""


def _add_train(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "train",
        help="train a learned part from a recorded dataset (intention: the intention transformer; skills: ACT; "
        "motions: the interactive-motion diffusion model)",
        description="Train a learned part of RHINO from a dataset that rhino-bt record made. Every epoch ends "
        "with a validation score, a resume file and the training curve; the same command again goes on from "
        "the last whole epoch.",
        epilog=_TRAIN_EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("what", choices=("intention", "skills", "motions", "motion-encoder"),
                   help="intention = the intention transformer; skills = the ACT policies of a scenario's skills; "
                   "motions = the interactive-motion diffusion model of a scenario's expressive motions; "
                   "motion-encoder = the clip encoder of rhino-bt eval motion (a gesture classifier)")
    p.add_argument("--data", type=Path, required=True, metavar="DIR", help="the recorded dataset")
    p.add_argument("--out", type=Path, metavar="FILE",
                   help="intention, motions, motion-encoder: the model file (.safetensors)")
    p.add_argument("--scenario", metavar="S",
                   help="skills, motions, motion-encoder: the scenario (dining, office or a file)")
    p.add_argument("--skill", action="append", default=[], metavar="K",
                   help="skills: train this skill only (repeatable; default: every ACT skill of the scenario)")
    p.add_argument("--size", choices=("cpu", "paper"), default="cpu",
                   help="skills: cpu = a small CNN and width 256, within the 30 Hz tick on 2 cores; paper = the "
                   "paper's ResNet-18 and width 512, for a GPU; motions: cpu = 2 encoder layers, batch 64, a guided "
                   "sample within the tick on 2 cores; paper = the paper's 4 layers and batch 512 (default: cpu)")
    p.add_argument(
        "--variant", choices=tuple(dict.fromkeys((*INTENTION_VARIANTS, *MOTION_VARIANTS))), default="full",
        help="intention: full = the paper's model; no_details = without the human details (the paper's ablation); "
        "last_frame = the current frame alone through an MLP (a baseline); motions: full = the paper's diffusion "
        "model; no_diffusion = the same transformer regressing the future; no_human = without the human's "
        "motion (the paper's baselines) (default: full)",
    )
    p.add_argument("--epochs", type=int, default=None, metavar="N",
                   help="epochs (default: 6; skills: 20; motions: 30; motion-encoder: 20)")
    p.add_argument("--batch-size", type=int, default=None, metavar="N",
                   help="samples per step (default: 256; skills: 32; motions: 64, --size paper 512; "
                   "motion-encoder: 256)")
    p.add_argument("--lr", type=float, default=None,
                   help="peak learning rate (default: 1e-3; skills, motions: 1e-4; motion-encoder: 1e-3)")
    p.add_argument(
        "--stride", type=int, default=None, metavar="K",
        help="one training sample every K frames per epoch, from a random offset (default: 4; skills, motions: 2; "
        "motion-encoder: 1)",
    )
    p.add_argument("--seed", type=int, default=0, help="initialisation, shuffles and dropout (default: 0)")
    p.add_argument("--device", choices=("cpu", "cuda"), default="cpu", help="where to train (default: cpu)")
    p.add_argument("--threads", type=int, default=None, metavar="N", help="CPU threads (default: torch's choice)")
    p.add_argument(
        "--max-minutes", type=float, default=None, metavar="M",
        help="stop after the epoch that passes M minutes (run long trainings in pieces)",
    )
    p.set_defaults(handler=_cmd_train)


def _cmd_train(args: argparse.Namespace) -> int:
    changes = {k: getattr(args, k) for k in ("epochs", "batch_size", "lr", "stride") if getattr(args, k) is not None}
    for key, value in changes.items():
        if value <= 0:
            print(f"rhino-bt train: --{key.replace('_', '-')} must be positive, got {value}", file=sys.stderr)
            return 2
    variants = {"intention": tuple(INTENTION_VARIANTS), "motions": tuple(MOTION_VARIANTS)}.get(args.what)
    if variants is not None and args.variant not in variants:
        print(f"rhino-bt train {args.what}: --variant {args.variant} is not one of {args.what}'s "
              f"({', '.join(variants)})", file=sys.stderr)
        return 2
    if args.what == "motion-encoder":
        if args.scenario is None or args.out is None:
            print("rhino-bt train motion-encoder: give --scenario (dining, office or a scenario file) and --out "
                  "FILE (.safetensors, e.g. motion_encoder.safetensors beside the motion model)", file=sys.stderr)
            return 2
        return train_motion_encoder_command(args.scenario, args.data, args.out,
                                            training=replace(EncoderTrainingConfig(seed=args.seed), **changes),
                                            device=args.device, threads=args.threads, max_minutes=args.max_minutes)
    if args.what == "motions":
        if args.scenario is None or args.out is None:
            print("rhino-bt train motions: give --scenario (dining, office or a scenario file) and --out FILE "
                  "(.safetensors)", file=sys.stderr)
            return 2
        return train_motions_command(args.scenario, args.data, args.out, variant=args.variant, size=args.size,
                                     training=replace(default_training(args.size, seed=args.seed), **changes),
                                     device=args.device, threads=args.threads, max_minutes=args.max_minutes)
    if args.what == "skills":
        if args.scenario is None:
            print("rhino-bt train skills: give --scenario (dining, office or a scenario file)", file=sys.stderr)
            return 2
        return train_skills_command(args.scenario, args.data, skills=args.skill, size=args.size,
                                    training=replace(SkillTrainingConfig(seed=args.seed), **changes),
                                    device=args.device, threads=args.threads, max_minutes=args.max_minutes)
    if args.out is None:
        print("rhino-bt train intention: give --out FILE (.safetensors)", file=sys.stderr)
        return 2
    training = replace(TrainingConfig(seed=args.seed), **changes)
    history = train_intention(args.data, args.out, variant=args.variant, training=training, device=args.device,
                              threads=args.threads, max_minutes=args.max_minutes)
    scored = [h for h in history if "val_map" in h]
    if scored:
        best = max(scored, key=lambda h: h["val_map"])
        print(f"{args.out}: best validation mAP {best['val_map']:.4f} (epoch {int(best['epoch'])} of "
              f"{len(history)})")
    return 0


def _cmd_record(args: argparse.Namespace) -> int:
    if args.episodes < 1 or args.jobs < 1 or args.minutes < 1:
        print("rhino-bt record: --episodes, --minutes and --jobs must be at least 1", file=sys.stderr)
        return 2
    if args.what == "intention":
        if not args.people:
            print("rhino-bt record intention: --people A-B is needed (e.g. --people 0-39)", file=sys.stderr)
            return 2
        return record_intention_command(
            args.scenario, people=args.people, minutes=args.minutes, seed=args.seed, out=args.out, jobs=args.jobs,
            ood_share=args.ood_share, evaluation=args.eval,
        )
    if args.what == "motions":
        if args.eval and not args.people:
            print("rhino-bt record motions --eval: give the held-out people, e.g. --people 50-59", file=sys.stderr)
            return 2
        return record_motions_command(
            args.scenario, motions=args.skill, episodes=args.episodes, seed=args.seed, out=args.out, jobs=args.jobs,
            people=args.people if args.eval else None,
        )
    return record_skills_command(
        args.scenario, skills=args.skill, episodes=args.episodes, seed=args.seed, out=args.out, jobs=args.jobs,
        ood_share=args.ood_share, interrupt_share=args.interrupt_share, perturb=not args.no_perturb,
        depth=args.depth,
    )


def _cmd_dataset(args: argparse.Namespace) -> int:
    if args.what == "info":
        for line in info_lines(args.directory):
            print(line)
        if args.plot is not None:
            drawn = plot_episode(args.directory, args.plot, args.episode)
            print(f"drew {drawn} into {args.plot}")
        return 0
    if args.what == "export":
        if args.lerobot is None:
            print("rhino-bt dataset export: --lerobot OUT is needed (the directory to write)", file=sys.stderr)
            return 2
        with progress_bar(0, "export", "episode", sys.stderr) as progress:
            done = export_lerobot(args.directory, args.lerobot, progress=lambda k, n: progress(k, n, ""))
        print(f"{done.out}: {done.episodes} episodes, {done.frames} frames, {done.videos} videos; tasks: "
              f"{', '.join(done.tasks)}")
        for note in (*done.notes, *(f"skipped {p} (no frames)" for p in done.skipped)):
            print(f"  {note}")
        return 0
    return check_command(args.directory, replays=args.replays, seed=args.seed)


def _add_perturb(p: argparse._ActionsContainer) -> None:
    p.add_argument(
        "--perturb",
        type=_non_negative,
        default=0,
        metavar="K",
        help="perturbation seed: 0 = none (default); K >= 1 nudges object and robot start poses, the "
        "human's timing and style, and the contact parameters, seeded and reproducible (docs/sim.md)",
    )


def _non_negative(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a whole number: {text!r}") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"must be 0 or more, not {value}")
    return value


def _seeds(text: str) -> list[int]:
    """``K``, ``A-B`` or ``A,B,C``: perturbation seeds, each 0 or more."""
    seeds: list[int] = []
    for part in text.split(","):
        first, dash, last = part.strip().partition("-")
        lo, hi = _non_negative(first), _non_negative(last) if dash else None
        if hi is not None and hi < lo:
            raise argparse.ArgumentTypeError(f"an empty range: {part!r}")
        seeds.extend(range(lo, (hi if hi is not None else lo) + 1))
    return seeds


def _people(text: str) -> list[int]:
    """``N`` (seeds 0..N-1), ``A-B`` or ``A,B,C``: simulated people's seeds."""
    if text.strip().isdigit():
        count = int(text)
        if count < 1:
            raise argparse.ArgumentTypeError("at least one person")
        return list(range(count))
    return _seeds(text)


def _add_eval(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "eval",
        help="evaluate the experts, the safety guard, the demos or the intention models in simulation",
        description="Evaluate the scripted experts (the paper's manipulation table) or the safety guard "
        "(a hand crossing a moving arm) in the simulation.",
        epilog=_EVAL_EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument(
        "what",
        choices=("experts", "skills", "safety", "demos", "intention", "motion"),
        help="what to evaluate: experts = the manipulation experts; skills = the learned skills (ACT) beside "
        "the experts on held-out layouts and people; safety = the guard against hand intrusions; "
        "demos = a demo script's --check over layouts, people and perturbation seeds; intention = the learned "
        "intention models (mAP, per-class AP, confusion matrix, per-tick cost); motion = the interactive-motion "
        "model and the paper's baselines (FID, JPE, Diversity, MModality)",
    )
    p.add_argument(
        "--scenario", metavar="NAME|FILE",
        help="the scenario: a name of scenarios/ (dining, office) or a scenario file (demos: the script "
        "scenarios/scripts/NAME_demo.yaml)",
    )
    p.add_argument("--script", metavar="FILE", help="demos: the script to check (default: the scenario's demo)")
    p.add_argument(
        "--policies", action="append", choices=("learned", "experts"), metavar="KIND",
        help="skills: learned (the scenario's ACT checkpoints) or experts; repeat for columns side by side "
        "(default: learned, then experts)",
    )
    p.add_argument(
        "--layout-offset", type=int, default=None, metavar="X",
        help="skills: the first layout seed (default: 1000, the first never recorded for training)",
    )
    p.add_argument(
        "--layouts", type=int, metavar="N",
        help="table layouts, seeds 0..N-1 (default: 40 per skill for experts, 3 for demos)",
    )
    p.add_argument(
        "--people", type=_people, metavar="N|A-B|A,B",
        help="simulated people: N = seeds 0..N-1 (experts: per layout; default 1), or for demos, intention and "
        "motion a range A-B or a list A,B,C (demos default: 0-2; intention, motion: e.g. 50-59, people never used "
        "in training; motion: one episode of each motion per person)",
    )
    p.add_argument(
        "--intention", choices=INTENTION_SOURCES, default=None,
        help="demos: where intentions come from (default: learned when the scenario names an intention model, "
        "else oracle)",
    )
    p.add_argument(
        "--motions", choices=MOTION_POLICIES, default="experts",
        help="demos: the motion skills' policies: experts (scripted) or learned (the scenario's motion diffusion "
        "model) (default: experts)",
    )
    p.add_argument(
        "--model", type=Path, action="append", metavar="FILE",
        help="intention: a model to score (repeat for several; default: the scenario's intention_model and the "
        "ablation and baseline files beside it); motion: NAME=FILE, full (Ours), no_diffusion or no_human to "
        "replace that row's file, another NAME for a row of its own (default: the scenario's motion model and "
        "the baselines beside it)",
    )
    p.add_argument(
        "--data", type=Path, metavar="DIR",
        help="intention, motion: score a recording instead of --people (motion: its held-out episodes, else its "
        "validation split)",
    )
    p.add_argument(
        "--encoder", type=Path, metavar="FILE",
        help="motion: the motion encoder (default: motion_encoder.safetensors beside the motion model; rhino-bt "
        "train motion-encoder makes it)",
    )
    p.add_argument(
        "--video", type=Path, metavar="DIR",
        help="motion: also one MP4 per motion into DIR: the person (head camera), the expert's reaction and the "
        "generated one side by side, on a held-out layout (needs OpenGL: MUJOCO_GL=egl)",
    )
    p.add_argument(
        "--samples", type=int, default=None, metavar="N",
        help=f"motion: windows scored, evenly spaced over the recording's (default: {MOTION_SAMPLES})",
    )
    p.add_argument(
        "--split", choices=("train", "validation", "test"), default="validation",
        help="intention --data: which split (default: validation)",
    )
    p.add_argument(
        "--minutes", type=int, default=2, metavar="M", help="intention --people: minutes per person (default: 2)"
    )
    p.add_argument("--ood", action="store_true", help="the out-of-distribution scenes")
    p.add_argument(
        "--exact-perception", action="store_true",
        help="experts, demos: perceive the simulated person exactly (default: through a tracker's errors, "
        "docs/perception.md; safety always measures the guard with exact perception)",
    )
    p.add_argument(
        "--perturb",
        type=_seeds,
        default=None,
        metavar="K",
        help="perturbation seed: 0 = none (default); K >= 1 nudges object and robot start poses, the "
        "human's timing and style, and the contact parameters (docs/sim.md); demos also take a range "
        "A-B or a list A,B,C (default for demos: 1-5)",
    )
    p.add_argument(
        "--jobs", type=int, default=1, metavar="N",
        help="demos: runs at once, one process each; intention, motion --people: recording processes (default: 1)",
    )
    p.add_argument(
        "--skill",
        action="append",
        metavar="NAME",
        help="experts: evaluate only this manipulation skill (repeat for several; default: all of them)",
    )
    p.add_argument(
        "--episodes", type=int, default=200, metavar="N", help="safety: episodes, skills in turn (default: 200)"
    )
    p.add_argument("--plot", metavar="FILE.png", help="safety: draw the latency histograms here")
    p.add_argument(
        "--json",
        metavar="FILE",
        help="save the figures here (default: runs/eval_experts_SCENARIO[_ood].json, runs/eval_safety_SCENARIO.json, "
        "runs/eval_motion_SCENARIO.json)",
    )
    p.set_defaults(handler=_cmd_eval)


def _add_validate(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "validate",
        help="check scenario and script files",
        description="Check scenario and script files: every problem is reported at once.",
        epilog=_VALIDATE_EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("files", nargs="+", metavar="FILE", help="scenario or script YAML files")
    p.set_defaults(handler=_cmd_validate)


def _add_render(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "render",
        help="draw a scenario's tree (or occupancy graph) as DOT, SVG or PNG",
        description="Draw the compiled behaviour tree of a scenario, or its occupancy graph.",
        epilog=_RENDER_EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("scenario", nargs="?", metavar="SCENARIO", help="a scenario YAML file")
    p.add_argument("-o", "--output", metavar="DIR", default="trees", help="output folder (default: trees)")
    p.add_argument("--format", choices=("dot", "svg", "png"), default="dot", help="output format (default: dot)")
    p.add_argument("--occupancy", action="store_true", help="draw the occupancy graph instead of the tree")
    p.add_argument("--all", action="store_true", help="regenerate the trees and graphs of scenarios/ in trees/")
    p.set_defaults(handler=_cmd_render)


def _add_tick(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "tick",
        help="run a scenario or script at 30 Hz",
        description=(
            "Run the compiled tree of a scenario (or the scenario of a script) against a backend. "
            "--dry replaces every policy by a timed stand-in whose progress reaches 1.0 when "
            "the skill's nominal_s has elapsed, on a simulated clock: deterministic, no models, "
            "no physics."
        ),
        epilog=_TICK_EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("target", nargs="?", metavar="SCENARIO|SCRIPT", help="a scenario or script file")
    mode = p.add_mutually_exclusive_group()
    mode.add_argument("--dry", action="store_true", help="timed stand-in policies, kinematic stand-in robot")
    mode.add_argument("--sim", action="store_true", help="the MuJoCo simulation with the scripted leader human")
    mode.add_argument("--robot", choices=("h1",), help="the real H1 over DDS, or sim-bridge (docs/robot.md)")
    p.add_argument("--script", metavar="FILE", help="an intention timeline to play against the scenario")
    p.add_argument("--seconds", type=float, metavar="S", help="how long to run (default: the script's duration_s)")
    p.add_argument("--realtime", action="store_true", help="follow the wall clock (default: as fast as possible)")
    p.add_argument("--log", metavar="FILE.jsonl", help="write the JSON-lines tick log here")
    p.add_argument(
        "--intention", choices=INTENTION_SOURCES, default=None,
        help="where intentions come from (--sim, --robot h1): learned = the scenario's intention model "
        "(intention_model:) on the perceived person; oracle = the script's ground truth; both go through the "
        "same debouncer and rules (default: learned when the scenario names a model, else oracle; --dry: oracle)",
    )
    sim = p.add_argument_group("simulation (--sim)")
    sim.add_argument("--layout", type=int, default=0, metavar="N", help="seed of the table layout (default: 0)")
    sim.add_argument("--person", type=int, metavar="N", help="seed of the simulated person (default: the script's)")
    sim.add_argument("--ood", action="store_true", help="the out-of-distribution scene (colours, clothing, clutter)")
    sim.add_argument(
        "--exact-perception", action="store_true",
        help="perceive the simulated person exactly (default: through a tracker's noise, dropouts and 2 frames "
        "of latency, docs/perception.md)",
    )
    _add_perturb(sim)
    sim.add_argument("--video", metavar="FILE.mp4", help="write a video: head camera and third person, 30 fps")
    sim.add_argument("--viewer", action="store_true", help="watch in MuJoCo's viewer (needs a display)")
    sim.add_argument(
        "--policies", choices=POLICY_KINDS, default=None,
        help="experts: the scripted experts, grasping through the physics (the default with --sim); learned: the "
        "scenario's own policies (ACT from each skill's checkpoint; the experts where a skill has no "
        "learned model yet); standin: reach toward the object and back, timed, nothing grasped. With --robot h1: "
        "standin (the default: the timed stand-ins) or learned (ACT from the head camera's rt/rhino/head_camera, "
        "e.g. sim-bridge --camera; the stand-ins for the other skills)",
    )
    sim.add_argument(
        "--motions", choices=MOTION_POLICIES, default="experts",
        help="--sim: the motion skills' policies: experts (the scripted ones, the default) or learned (the "
        "scenario's motion diffusion model, generating at 3 Hz off the tick thread; docs/motions.md)",
    )
    robot = p.add_argument_group("the robot over DDS (--robot h1; needs pip install '.[h1]')")
    robot.add_argument("--iface", metavar="NAME", help="the network interface the robot is on (lo: sim-bridge)")
    robot.add_argument("--domain", type=int, default=0, metavar="N", help="DDS domain (default: 0, the real H1's)")
    robot.add_argument("--dry-run", action="store_true", help="connect, read, print the state, send nothing")
    p.add_argument("--json", metavar="FILE", help="write the run summary as JSON here")
    p.add_argument("--check", action="store_true", help="exit 1 when the script's expect block does not hold")
    p.add_argument("--quiet", action="store_true", help="print only problems")
    p.set_defaults(handler=_cmd_tick)


def _add_bench(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "bench",
        help="measure tick cost against the plain state machine, and compile time",
        description=(
            "Tick the tree of a script's scenario (by default the dining demo's) and the paper's "
            "Algorithm 1 as a plain state machine on the same script; compare their outputs and print "
            "the tick costs side by side with their ratio, and the compile time of that scenario."
        ),
        epilog=_BENCH_EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument(
        "--script", metavar="FILE", default=str(DEMO_SCRIPT),
        help="the script to drive both with; its scenario's tree is ticked (default: the dining demo)",
    )
    p.add_argument("--repeat", type=int, default=3, help="how many runs of each (default: 3)")
    p.add_argument("--json", metavar="FILE", help="also write the figures as JSON")
    p.add_argument("--sim", action="store_true", help="instead: how fast --sim runs, headless and with --video")
    p.add_argument(
        "--dds", action="store_true",
        help="instead: the LowCmd -> LowState round trip through sim-bridge on loopback (needs '.[h1]')",
    )
    p.add_argument(
        "--learned", action="store_true",
        help="instead: one 30 Hz tick with the learned intention and an ACT skill active (dining pick_can), "
        "physics and rendering apart, against the deadline; then dining's wave on the wall clock by its expert "
        "and by the motion diffusion model (the tick's p99 growth, each generation's time)",
    )
    p.set_defaults(handler=_cmd_bench)


_BRIDGE_EPILOG = """\
examples:
  rhino-bt sim-bridge --world dining --script scenarios/scripts/dining_demo.yaml
      serve the dining world on DDS domain 1, interface lo; the human plays the script from
      the first LowCmd on. In another terminal:
      rhino-bt tick scenarios/scripts/dining_demo.yaml --robot h1 --iface lo --domain 1 --check
  rhino-bt sim-bridge --world office --seconds 60
      the office world with no human, for 60 s
  rhino-bt sim-bridge --scenario scenarios/office.yaml --seconds 60
      the same, the world taken from a scenario file (or a name of scenarios/)
needs pip install '.[h1]' (Cyclone DDS 0.10.x); stops on Ctrl-C or SIGTERM.
"""


def _add_sim_bridge(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "sim-bridge",
        help="a MuJoCo H1 that speaks the real robot's DDS topics",
        description=(
            "Run the MuJoCo world in real time behind the H1's DDS topics: rt/lowcmd and rt/lowstate "
            "(arm motors 12-19, PD at 500 Hz), rt/inspire/cmd and rt/inspire/state, and the project's "
            "rt/rhino/human_hands and rt/rhino/human_features with the simulated person as the robot's perception "
            "would report them (hand points; arms, fingers and nearest objects, for --intention learned)."
        ),
        epilog=_BRIDGE_EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument(
        "--world", choices=WORLD_NAMES, help="the world (default: the script's or the scenario's, else dining)"
    )
    given = p.add_mutually_exclusive_group()
    given.add_argument("--script", metavar="FILE", help="the script the simulated human plays (default: no human)")
    given.add_argument(
        "--scenario", metavar="NAME|FILE",
        help="serve this scenario's world, no human: a name of scenarios/ (dining, office) or a scenario file",
    )
    p.add_argument("--domain", type=int, default=1, metavar="N", help="DDS domain (default: 1)")
    p.add_argument("--iface", default="lo", metavar="NAME", help="network interface (default: lo)")
    p.add_argument("--layout", type=int, default=0, metavar="N", help="seed of the table layout (default: 0)")
    p.add_argument("--person", type=int, metavar="N", help="seed of the simulated person (default: the script's)")
    p.add_argument("--seconds", type=float, metavar="S", help="stop after S seconds (default: run until stopped)")
    p.add_argument(
        "--camera", action="store_true",
        help="also render the head camera's view (120 x 160, what the skill policies train on) and publish it on "
        "rt/rhino/head_camera at about 30 Hz, for tick --robot h1 --policies learned; rendering takes 9-15 ms of "
        "the physics loop a frame on 2 cores, more under load (off by default; needs OpenGL: MUJOCO_GL=egl headless)",
    )
    p.set_defaults(handler=_cmd_sim_bridge)


def _cmd_sim_bridge(args: argparse.Namespace) -> int:
    script = dsl.load_script(args.script) if args.script else None
    scenario = script.scenario if script is not None else None
    if args.scenario:
        scenario = resolve_scenario(args.scenario)
    world = args.world or (scenario.world if scenario is not None else "dining")
    if scenario is not None:
        source = args.script or args.scenario
        require_sim(
            scenario, "sim-bridge", source=source, timeline=script.timeline if script is not None else (),
            instead="tick --dry runs a script without the simulation and DDS",
        )
        if scenario.world != world:
            print(f"rhino-bt sim-bridge: {source} plays the {scenario.world} world, not {world}", file=sys.stderr)
            return 2
    require_cyclonedds("sim-bridge")
    from rhino_bt.backends.h1_dds.sim_bridge import HEAD_VIEWS, make_bridge, serve  # needs cyclonedds (the h1 extra)

    bridge = make_bridge(
        world, domain=args.domain, iface=args.iface, script=script, layout=args.layout, person_seed=args.person,
        camera=HEAD_VIEWS if args.camera else (),
    )
    print(f"sim-bridge: {world} world on DDS domain {args.domain}, interface {args.iface}", flush=True)
    stats = serve(bridge, args.seconds)
    print(stats.format(), flush=True)
    return 0


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``rhino-bt``."""
    parser = argparse.ArgumentParser(
        prog="rhino-bt",
        description=(
            "rhino-bt: RHINO's humanoid-human-object interaction as a declarative behaviour tree. "
            "Write a scenario in YAML, validate it, render its tree, tick it."
        ),
        epilog="run 'rhino-bt COMMAND --help' for a command's options and examples",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    _add_validate(sub)
    _add_render(sub)
    _add_tick(sub)
    _add_bench(sub)
    _add_eval(sub)
    _add_sim_bridge(sub)
    _add_record(sub)
    _add_dataset(sub)
    _add_train(sub)
    return parser


def _cmd_validate(args: argparse.Namespace) -> int:
    return validate_command(list(args.files), sys.stdout, sys.stderr)


def _cmd_render(args: argparse.Namespace) -> int:
    status: int = render_command(args)
    return status


def _cmd_bench(args: argparse.Namespace) -> int:
    if args.dds:
        require_cyclonedds("bench --dds")
        return bench_dds_command(args)
    if args.learned:
        return bench_learned_command(args)
    status: int = bench_sim_command(args) if args.sim else bench_command(args)
    return status


def _cmd_eval(args: argparse.Namespace) -> int:
    if args.what == "demos":
        return _cmd_eval_demos(args)
    if not args.scenario:
        print(f"rhino-bt eval {args.what}: --scenario NAME|FILE is needed (e.g. --scenario dining)", file=sys.stderr)
        return 2
    perturbs = args.perturb if args.perturb is not None else [0]
    if len(perturbs) != 1:
        print(f"rhino-bt eval {args.what}: --perturb takes one seed here (rerun for each)", file=sys.stderr)
        return 2
    if args.what == "safety":
        if args.episodes < 1:
            print("rhino-bt eval safety: --episodes must be at least 1", file=sys.stderr)
            return 2
        if args.ood:
            print("rhino-bt eval safety: --ood is for eval experts and demos only", file=sys.stderr)
            return 2
        return eval_safety_command(
            args.scenario, episodes=args.episodes, json_path=args.json, plot_path=args.plot, perturb=perturbs[0]
        )

    if args.what == "intention":
        return _cmd_eval_intention(args)
    if args.what == "motion":
        return _cmd_eval_motion(args)
    if args.what == "skills":
        return _cmd_eval_skills(args, perturbs[0])
    layouts = 40 if args.layouts is None else args.layouts
    people_seeds = [0] if args.people is None else args.people
    if people_seeds != list(range(len(people_seeds))):
        print("rhino-bt eval experts: --people N (seeds 0..N-1)", file=sys.stderr)
        return 2
    people = len(people_seeds)
    if layouts < 1 or people < 1:
        print("rhino-bt eval: --layouts and --people must be at least 1", file=sys.stderr)
        return 2
    return eval_experts_command(
        args.scenario,
        exact_perception=args.exact_perception,
        layouts=layouts,
        people=people,
        ood=args.ood,
        json_path=args.json,
        skills=args.skill,
        perturb=perturbs[0],
    )


def _cmd_eval_skills(args: argparse.Namespace, perturb: int) -> int:
    layouts = 20 if args.layouts is None else args.layouts
    people = list(range(TRAIN_PEOPLE_BELOW, TRAIN_PEOPLE_BELOW + 10)) if args.people is None else args.people
    if layouts < 1 or not people:
        print("rhino-bt eval skills: --layouts and --people must be at least 1", file=sys.stderr)
        return 2
    return eval_skills_command(
        args.scenario, policies=args.policies or ("learned", "experts"), layouts=layouts,
        layout_offset=TRAIN_LAYOUTS_BELOW if args.layout_offset is None else args.layout_offset, people=people,
        ood=args.ood, skills=args.skill, perturb=perturb or 1, json_path=args.json,
    )


def _cmd_eval_demos(args: argparse.Namespace) -> int:
    if args.script:
        script = Path(args.script)
    elif args.scenario:
        script = SCRIPTS_DIR / f"{Path(args.scenario).stem}_demo.yaml"
        if not script.is_file():
            print(f"rhino-bt eval demos: no demo script {script}; name one with --script FILE", file=sys.stderr)
            return 2
    else:
        print("rhino-bt eval demos: --script FILE or --scenario NAME is needed", file=sys.stderr)
        return 2
    layouts = 3 if args.layouts is None else args.layouts
    people = [0, 1, 2] if args.people is None else args.people
    if layouts < 1 or args.jobs < 1:
        print("rhino-bt eval demos: --layouts, --people and --jobs must be at least 1", file=sys.stderr)
        return 2
    return eval_demos_command(
        script,
        layouts=layouts,
        people=people,
        perturbs=args.perturb if args.perturb is not None else [1, 2, 3, 4, 5],
        ood=args.ood,
        jobs=args.jobs,
        json_path=args.json,
        exact_perception=args.exact_perception,
        intention=args.intention,
        motions=args.motions,
    )


def _cmd_eval_intention(args: argparse.Namespace) -> int:
    if not args.scenario:
        print("rhino-bt eval intention: --scenario NAME is needed", file=sys.stderr)
        return 2
    if args.minutes < 1 or args.jobs < 1:
        print("rhino-bt eval intention: --minutes and --jobs must be at least 1", file=sys.stderr)
        return 2
    if (args.people is None) == (args.data is None):
        print("rhino-bt eval intention: give --people LIST (simulated people, recorded now) or --data DIR",
              file=sys.stderr)
        return 2
    json_path = Path(args.json) if args.json else None
    if args.data is not None:
        eval_intention_command(args.scenario, data=args.data, splits=(args.split,), models=args.model,
                               json_path=json_path, what=f"{args.data} ({args.split} split)")
        return 0
    held_out = args.people[0] >= TRAIN_PEOPLE_BELOW
    if any((p >= TRAIN_PEOPLE_BELOW) != held_out for p in args.people):
        print(f"rhino-bt eval intention --people: all at or above {TRAIN_PEOPLE_BELOW} (held out) or all below, "
              "not both", file=sys.stderr)
        return 2
    with tempfile.TemporaryDirectory(prefix="rhino_eval_intention_") as tmp:
        with contextlib.redirect_stdout(sys.stderr):  # the recording's own summary is progress here
            record_intention_command(args.scenario, people=args.people, minutes=args.minutes, seed=0, out=Path(tmp),
                                     jobs=args.jobs, evaluation=held_out)
        eval_intention_command(args.scenario, data=Path(tmp), splits=SPLITS, models=args.model, json_path=json_path,
                               what=f"people {span(args.people)} ({args.minutes} min each, recorded now)")
    return 0


def _cmd_eval_motion(args: argparse.Namespace) -> int:
    samples = MOTION_SAMPLES if args.samples is None else args.samples
    if samples < 2 or args.jobs < 1:
        print("rhino-bt eval motion: --samples must be at least 2 and --jobs at least 1", file=sys.stderr)
        return 2
    if (args.people is None) == (args.data is None):
        print("rhino-bt eval motion: give --people LIST (held-out people, e.g. 50-59, recorded now) or --data DIR "
              "(a rhino-bt record motions --eval recording)", file=sys.stderr)
        return 2
    if args.people is not None and min(args.people) < TRAIN_PEOPLE_BELOW:
        print(f"rhino-bt eval motion --people: held-out people only ({TRAIN_PEOPLE_BELOW} and above), e.g. --people "
              f"{TRAIN_PEOPLE_BELOW}-{TRAIN_PEOPLE_BELOW + 9} (a single number N means people 0..N-1)", file=sys.stderr)
        return 2
    scenario = resolve_scenario(args.scenario)
    data = args.data
    what = str(data)
    if data is None:
        data = Path("runs") / f"motions_heldout_{scenario.id}_{span(args.people)}"
        with contextlib.redirect_stdout(sys.stderr):  # the recording's own summary is progress here
            record_motions_command(args.scenario, motions=None, episodes=len(args.people), seed=0, out=data,
                                   jobs=args.jobs, people=args.people)
        what = f"people {span(args.people)} ({data})"
    splits, note = evaluation_splits(data)
    frames = MotionFrames.load(data, scenario, PROFILES[scenario.robot], splits)
    eval_motion_command(scenario, frames, data=data, what=what, models=args.model or (), encoder=args.encoder,
                        samples=samples, json_path=Path(args.json) if args.json else None,
                        notes=[note] if note else [])
    if args.video:
        motion_videos(args.scenario, args.video, people=args.people or [TRAIN_PEOPLE_BELOW])
    return 0


def _cmd_tick(args: argparse.Namespace) -> int:
    if not args.robot and (args.iface or args.dry_run):
        print("rhino-bt tick: --iface and --dry-run go with --robot h1", file=sys.stderr)
        return 2
    if args.robot and not args.iface:
        print("rhino-bt tick: --robot h1 needs --iface NAME (lo for rhino-bt sim-bridge; see docs/robot.md)",
              file=sys.stderr)
        return 2
    if args.robot:
        require_cyclonedds("tick --robot h1")
    if args.robot and args.dry_run:
        dry_run_h1(args.domain, args.iface, sys.stdout)
        return 0
    sim_only = args.video or args.viewer or args.ood or args.person is not None or args.layout or args.perturb
    if not args.sim and sim_only:
        print("rhino-bt tick: --video, --viewer, --layout, --person, --ood and --perturb go with --sim",
              file=sys.stderr)
        return 2
    if args.intention == "learned" and not (args.sim or args.robot):
        print("rhino-bt tick: --intention learned needs a perceived person: --sim or --robot h1 (--dry's "
              "stand-in person has no features)", file=sys.stderr)
        return 2
    target = args.target or str(DEMO_SCRIPT)
    loaded = dsl.load(target)
    if args.script:
        script = dsl.load_script(args.script)
    elif isinstance(loaded, Script):
        script = loaded
    else:
        script = script_for(loaded, args.seconds or 30.0)
    if args.sim:
        options = SimOptions(
            layout=args.layout, person=args.person, ood=args.ood, video=args.video,
            realtime=args.realtime or args.viewer, viewer=args.viewer, policies=args.policies or "experts",
            perturb=args.perturb, exact_perception=args.exact_perception, intention=args.intention,
            motions=args.motions,
        )
        summary = run_sim(script, seconds=args.seconds, log_path=args.log, options=options)
        if args.video and not args.quiet:
            print(f"video: {args.video}")
    elif args.robot:
        if args.policies == "experts":
            print("rhino-bt tick: --policies experts needs --sim (the scripted experts read the simulated world); "
                  "with --robot h1 use standin (the default) or learned (docs/robot.md)", file=sys.stderr)
            return 2
        try:
            summary = run_h1(script, domain=args.domain, iface=args.iface, seconds=args.seconds, log_path=args.log,
                             intention=args.intention, policies=args.policies or "standin")
        except KeyboardInterrupt:
            print("rhino-bt tick: stopped by Ctrl-C: the arms were held, then released to damping", file=sys.stderr)
            return 130
    else:
        summary = run_dry(script, seconds=args.seconds, log_path=args.log, realtime=args.realtime)
    if not args.quiet:
        print(summary.format())
        if args.sim or args.robot:
            kind = args.intention or default_intention(script.scenario)
            model = script.scenario.intention_model
            where = f" ({script.scenario.resolve(model.checkpoint)})" if kind == "learned" and model else ""
            print(f"  intention: {kind}{where}")
    if args.json:
        Path(args.json).write_text(json.dumps(summary.as_dict(), indent=2) + "\n", encoding="utf-8")
    if args.check:
        if script.expect is None:
            print(f"{script.source}: error: --check needs an expect block in the script", file=sys.stderr)
            return 2
        problems = summary.check(script.expect)
        for problem in problems:
            print(f"{script.source}: check failed: {problem}", file=sys.stderr)
        if problems:
            return 1
        if not args.quiet:
            print("check: ok")
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``rhino-bt`` with ``argv`` (the process arguments when None); returns the exit status."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        status: int = args.handler(args)
    except ScenarioError as error:
        for diagnostic in error.diagnostics:
            print(diagnostic, file=sys.stderr)
        return error.exit_code
    except RhinoError as error:
        print(f"rhino-bt: error: {error}", file=sys.stderr)
        return error.exit_code
    return status


if __name__ == "__main__":
    sys.exit(main())
