"""The learned intention source: the intention transformer reading what perception reports.

Each tick the loop hands the source the observation and the occupancy
(:class:`~rhino_bt.intent.source.IntentionSource`); the source

- turns the perceived human into the model's 67 features (:func:`rhino_bt.sim.perception.feature_vector`,
  the nearest-object one-hot over the scenario world's five objects) and the occupancy into its
  one-hot, normalised as in training (:mod:`rhino_bt.intent.model.features`); a tick without
  a perceived human is a frame with the perceived flag 0, as in the recordings;
- embeds that frame once and keeps the last ``history`` frames' tokens, so a tick costs one
  frame's embedding and one pass of the transformer whose last layer reads out the current frame
  only (:class:`rhino_bt.intent.model.modeling.IntentionTransformer`);
- before a whole history has been seen, repeats the first frame, as the training windows do at
  the start of a recording;
- answers the softmax probabilities, which then go through the same debouncer and acceptance
  rules as the oracle's.

:func:`learned_source` builds it from the scenario's ``intention_model:`` entry and turns a
missing, corrupt or mismatched model file into a diagnostic at that line, before the run starts.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import torch

from rhino_bt.checkpoint import CheckpointError
from rhino_bt.errors import Diagnostic, Mark, ScenarioError
from rhino_bt.intent.model.configuration import InputLayout
from rhino_bt.intent.model.features import model_inputs, occupancy_indices
from rhino_bt.intent.model.storage import LoadedModel, load_model
from rhino_bt.scenario import Scenario
from rhino_bt.signals import Observation
from rhino_bt.sim.perception import FEATURE_DIM, feature_vector


class LearnedIntentionSource:
    """Intention probabilities from a trained model (module docstring).

    Args:
        loaded: the model, from :func:`rhino_bt.intent.model.storage.load_model`.
        threads: torch's intra-op threads (process-wide; 1 by default: one frame's matrices
            gain nothing from more, and the physics or the robot's I/O needs the other core).
    """

    def __init__(self, loaded: LoadedModel, threads: int | None = 1) -> None:
        if threads:
            torch.set_num_threads(threads)
        self.loaded = loaded
        self.layout: InputLayout = loaded.config.layout
        self.classes = self.layout.classes
        self._history = loaded.config.window
        self._tokens: torch.Tensor | None = None
        self._last_t = -np.inf
        self._zeros = np.zeros((1, FEATURE_DIM), np.float32)

    def reset(self) -> None:
        """Forget the history (a new run)."""
        self._tokens = None
        self._last_t = -np.inf

    def probabilities(self, t: float, observation: Observation, occupancy: Mapping[str, str]) -> np.ndarray:
        """This tick's probabilities, in ``classes`` order (module docstring)."""
        if t < self._last_t:
            self.reset()
        self._last_t = t
        human = observation.human
        seen = human is not None and human.features is not None
        row = feature_vector(human, self.layout.objects)[None] if seen and human is not None else self._zeros
        body, details = model_inputs(self.layout, self.loaded.norm, row, np.array([seen]),
                                     occupancy_indices(self.layout, occupancy)[None])
        model = self.loaded.model
        with torch.inference_mode():
            token = model.tokens(torch.from_numpy(body), torch.from_numpy(details))
            if self._tokens is None:
                self._tokens = token.expand(self._history, -1).clone()
            else:
                self._tokens = torch.cat([self._tokens[1:], token])
            logits = model.forward_tokens(self._tokens[None])
            out: np.ndarray = torch.softmax(logits[0], -1).numpy().astype(np.float64)
        return out


def learned_source(scenario: Scenario, threads: int | None = 1) -> LearnedIntentionSource:
    """The learned source of the model ``scenario`` names (``intention_model:``).

    Raises:
        ScenarioError: when the scenario names no model, or its file is missing, corrupt or
            trained for another scenario layout: a diagnostic at the scenario's line.
    """
    spec = scenario.intention_model
    if spec is None:
        raise ScenarioError([Diagnostic(
            Mark(scenario.source, 1, 1), f"scenario '{scenario.id}' names no intention model",
            "add intention_model: {checkpoint: PATH} (docs/dsl.md), or run with --intention oracle",
        )])
    try:
        loaded = load_model(scenario.resolve(spec.checkpoint), InputLayout.of(scenario))
    except CheckpointError as exc:
        raise ScenarioError([Diagnostic(
            spec.mark, str(exc), "rhino-bt train intention makes it (docs/intention.md); --intention oracle runs "
            "without it",
        )]) from exc
    return LearnedIntentionSource(loaded, threads)
