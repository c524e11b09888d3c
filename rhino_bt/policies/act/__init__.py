"""ACT (Action Chunking with Transformers), RHINO's policy for a manipulation skill, in plain torch.

One policy per skill reads the joint state and camera images and predicts a chunk of the next
actions with a learned success signal; at run time a chunk is predicted every tick and the
chunks are temporally ensembled. In LeRobot's manner: :mod:`.configuration` (the sizes, two
named presets), :mod:`.modeling` (the network and the ensembler), :mod:`.augment` (training-time
image and state augmentation) and :mod:`.storage` (the checkpoint).
"""

from rhino_bt.policies.act.augment import AugmentConfig, add_state_noise, augment_images
from rhino_bt.policies.act.configuration import (
    ACTION,
    ACTION_IS_PAD,
    OBS_IMAGES,
    OBS_STATE,
    SUCCESS,
    ACTConfig,
    cpu_config,
    paper_config,
)
from rhino_bt.policies.act.modeling import ACTPolicy, TemporalEnsembler
from rhino_bt.policies.act.storage import ACTNormalisation, LoadedACT, load_act, save_act

__all__ = [
    "ACTION",
    "ACTION_IS_PAD",
    "OBS_IMAGES",
    "OBS_STATE",
    "SUCCESS",
    "ACTConfig",
    "ACTNormalisation",
    "ACTPolicy",
    "AugmentConfig",
    "LoadedACT",
    "TemporalEnsembler",
    "add_state_noise",
    "augment_images",
    "cpu_config",
    "load_act",
    "paper_config",
    "save_act",
]
