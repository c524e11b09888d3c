"""RHINO's interactive-motion model: a diffusion transformer that predicts the robot's next joints.

From the last second of the human's body and of the robot's own arm and hand joints, and the
human's intention, the model denoises the robot's next ten frames (DDIM with classifier-free
guidance on the intention). In LeRobot's manner: :mod:`.configuration` (the sizes, the paper's
preset and the ablation flags) and :mod:`.modeling` (the normalisation, the schedule, the
denoiser, the loss and the sampler, and the baselines without diffusion, without human motion
and of zero velocity).
"""

from rhino_bt.policies.diffusion.configuration import (
    FEEDFORWARD_ACTIVATIONS,
    MotionDiffusionConfig,
    cpu_config,
    paper_config,
)
from rhino_bt.policies.diffusion.modeling import (
    NULL_CLASS,
    MotionBatch,
    MotionDenoiser,
    MotionDiffusion,
    MotionNormalisation,
    cosine_alpha_bar,
    ddim_timesteps,
    motion_loss,
    timestep_embedding,
    zero_velocity,
)

__all__ = [
    "FEEDFORWARD_ACTIVATIONS",
    "NULL_CLASS",
    "MotionBatch",
    "MotionDenoiser",
    "MotionDiffusion",
    "MotionDiffusionConfig",
    "MotionNormalisation",
    "cosine_alpha_bar",
    "cpu_config",
    "ddim_timesteps",
    "motion_loss",
    "paper_config",
    "timestep_embedding",
    "zero_velocity",
]
