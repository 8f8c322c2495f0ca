"""The skinning networks: geodesic-aware bone probabilities, top-k selection, weights.

- :class:`BoneProbabilityModule` (paper §3.3, appendix A.1): a three-layer MLP (hidden 256,
  ReLU) scores every (vertex, joint) pair from :func:`~.features.pair_features`; its sigmoid
  is P(joint influences vertex), trained with binary cross-entropy against DESIGN §7's
  influence rule (ground-truth weight ``>= 0.05``).
- :func:`top_k_joints`: the k (= 6) most probable joints of every vertex.
- :class:`WeightPredictor`: a per-vertex network over the k selected pairs (a shared pair
  encoder, a max-pooled summary of the k, a scorer per pair) whose softmax over the k are
  the vertex's weights; trained with the KL divergence to the ground truth. Its pairs are
  :func:`~.features.weight_features`: the module's inputs and the vertex's place along the
  handle segment.
- :class:`SkinningModel`: both together. ``selection="geodesic"`` picks the k joints with
  the probability module; ``selection="knn"`` is the static baseline that picks the k
  Euclidean-nearest handles (RigNet vs RigNet* in the paper) and has no probability module.
  ``heat_prior=True`` makes bone heat (Blender's Automatic Weights, :mod:`.bone_heat`) a
  prior the weight predictor corrects: the bone-heat weight ``h`` of every selected pair is
  one more input, and ``log(h + HEAT_EPS)`` is added to the pair's logit, so an untrained
  predictor's weights are bone heat's renormalized over the k selected joints and training
  learns a residual on them. The probability module still picks the k joints.
  :meth:`SkinningModel.predict` scores the pairs with a bfloat16 screen first and in float32
  only where the top k could depend on it: the same selection as float32 everywhere.

Explained in lesson 05.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import cast

import numpy as np
import torch
from torch import nn

from ..runs import dataclass_from_dict
from .features import (
    N_PAIR_FEATURES,
    N_WEIGHT_FEATURES,
    SkinFeatures,
    pair_features,
    weight_features,
)

SELECTIONS = ("geodesic", "knn")
#: Bound on |bfloat16 screen - float32 logit| of the probability module that
#: :meth:`SkinningModel.predict` relies on (measured: at most 0.083 on bench rig's mesh and
#: 16 zoo test characters).
SCREEN_MARGIN = 0.25
#: Added to a bone-heat weight before its log is a prior logit: bone heat's zeros (its
#: cut-off below 0.025) become log(0.01) = -4.6, a prior the network can still overrule.
HEAT_EPS = 0.01


def _fast_bfloat16() -> bool:
    """Whether this CPU multiplies bfloat16 matrices natively (AMX or AVX512-BF16)."""
    checks = ("_is_amx_tile_supported", "_is_avx512_bf16_supported")
    return any(getattr(torch.cpu, name, lambda: False)() for name in checks)


@dataclass(frozen=True)
class SkinningConfig:
    """Architecture of a :class:`SkinningModel` (stored as a checkpoint's ``config.json``).

    Attributes
    ----------
    selection : str
        ``"geodesic"`` (probability module + top-k) or ``"knn"`` (Euclidean k-nearest).
    k : int
        Joints kept per vertex (6, as in the paper).
    prob_hidden : int
        Hidden width of the probability MLP (256 in the paper).
    weight_hidden : int
        Hidden width of the weight predictor.
    resolution : int
        Voxel resolution of the volumetric distance feature.
    n_pair_features : int
        Inputs per (vertex, joint) pair of the probability module.
    n_weight_features : int
        Geometric inputs per selected pair of the weight predictor
        (:func:`~.features.weight_features`).
    heat_prior : bool
        The weight predictor corrects bone heat (the module docstring): one more input per
        pair, its bone-heat weight, and ``log(heat + HEAT_EPS)`` added to its logits. Such
        a model needs :attr:`~.features.SkinFeatures.heat`. Checkpoints written before
        the option read as ``False``.
    """

    selection: str = "geodesic"
    k: int = 6
    prob_hidden: int = 256
    weight_hidden: int = 128
    resolution: int = 64
    n_pair_features: int = N_PAIR_FEATURES
    n_weight_features: int = N_WEIGHT_FEATURES
    heat_prior: bool = False

    def __post_init__(self):
        if self.selection not in SELECTIONS:
            raise ValueError(f"selection must be one of {SELECTIONS}, got {self.selection!r}")
        if self.k < 1:
            raise ValueError(f"k must be at least 1, got {self.k}")
        if self.n_pair_features != N_PAIR_FEATURES:
            raise ValueError(
                f"this library builds {N_PAIR_FEATURES} features per pair; the config asks for "
                f"{self.n_pair_features}"
            )
        if self.n_weight_features != N_WEIGHT_FEATURES:
            raise ValueError(
                f"this library's weight predictor reads {N_WEIGHT_FEATURES} features per pair; "
                f"the config asks for {self.n_weight_features}"
            )
        if not isinstance(self.heat_prior, bool):
            raise ValueError(f"heat_prior must be true or false, got {self.heat_prior!r}")

    def to_dict(self) -> dict:
        return asdict(self)

    @classmethod
    def from_dict(cls, d: dict) -> SkinningConfig:
        """Inverse of :meth:`to_dict`; unknown keys are an error naming them."""
        return dataclass_from_dict(cls, d, "skinning config")


class BoneProbabilityModule(nn.Module):
    """Three-layer MLP: (…, N_PAIR_FEATURES) pair features -> (…) influence logits."""

    def __init__(self, n_in: int = N_PAIR_FEATURES, hidden: int = 256):
        super().__init__()
        self.net = nn.Sequential(
            nn.Linear(n_in, hidden),
            nn.ReLU(),
            nn.Linear(hidden, hidden),
            nn.ReLU(),
            nn.Linear(hidden, 1),
        )

    def forward(self, pairs: torch.Tensor) -> torch.Tensor:
        return self.net(pairs).squeeze(-1)

    def screen(self, pairs: torch.Tensor) -> torch.Tensor:
        """:meth:`forward` with the hidden 256 x 256 layer in bfloat16: (…, F) -> (…) logits
        within a few hundredths of the float32 ones, at a fraction of the time on a CPU with
        bfloat16 matrix units."""
        first, last = self.net[0], self.net[4]
        hidden = cast(nn.Linear, self.net[2])
        h = first(pairs).relu_().bfloat16()
        h = nn.functional.linear(h, hidden.weight.bfloat16(), hidden.bias.bfloat16()).relu_()
        return last(h.float()).squeeze(-1)


class WeightPredictor(nn.Module):
    """Per-vertex weights over k selected joints.

    ``forward(pairs (V, k, F), mask (V, k) bool, prior (V, k) optional) -> (V, k)``
    log-weights: a pair encoder, a max-pool over the vertex's valid pairs as context, a
    scorer of [pair, context], the prior logits added when given, and a log-softmax over
    the valid pairs (masked ones get weight 0).
    """

    def __init__(self, n_in: int = N_WEIGHT_FEATURES, hidden: int = 128):
        super().__init__()
        self.encode = nn.Sequential(
            nn.Linear(n_in, hidden), nn.ReLU(), nn.Linear(hidden, hidden), nn.ReLU()
        )
        self.score = nn.Sequential(nn.Linear(2 * hidden, hidden), nn.ReLU(), nn.Linear(hidden, 1))

    def forward(
        self, pairs: torch.Tensor, mask: torch.Tensor, prior: torch.Tensor | None = None
    ) -> torch.Tensor:
        h = self.encode(pairs)  # (V, k, H)
        ctx = h.masked_fill(~mask[..., None], -1e4).max(dim=1).values  # (V, H)
        # score[0] of [h, ctx] = h W_h^T + (ctx W_c^T + b): the context half once per vertex
        first, n_h = cast(nn.Linear, self.score[0]), h.shape[2]
        own = nn.functional.linear(h, first.weight[:, :n_h])
        shared = nn.functional.linear(ctx, first.weight[:, n_h:], first.bias)
        logits = self.score[1:](own + shared[:, None]).squeeze(-1)
        if prior is not None:
            logits = logits + prior
        return torch.log_softmax(logits.masked_fill(~mask, -1e9), dim=1)


def top_k_joints(scores: torch.Tensor | np.ndarray, k: int, largest: bool = True) -> np.ndarray:
    """The k best joints of every vertex, best first.

    Parameters
    ----------
    scores : (V, J) array or tensor
        Higher is better (``largest=True``, probabilities) or lower is better (distances).
    k : int
        How many to keep; ``min(k, J)`` when the skeleton has fewer joints.
    largest : bool

    Returns
    -------
    (V, min(k, J)) int64 array of joint indices
    """
    s = torch.as_tensor(np.asarray(scores) if not torch.is_tensor(scores) else scores)
    return torch.topk(s, min(k, s.shape[1]), dim=1, largest=largest).indices.cpu().numpy()


class SkinningModel(nn.Module):
    """Joint selection + weight prediction (see the module docstring).

    Parameters
    ----------
    config : SkinningConfig
    """

    def __init__(self, config: SkinningConfig):
        super().__init__()
        self.config = config
        self.probability = (
            BoneProbabilityModule(config.n_pair_features, config.prob_hidden)
            if config.selection == "geodesic"
            else None
        )
        self.weights = WeightPredictor(
            config.n_weight_features + int(config.heat_prior), config.weight_hidden
        )

    @property
    def device(self) -> torch.device:
        """Where the model's parameters are (its inputs are moved there)."""
        return next(self.parameters()).device

    def influence_logits(self, f: SkinFeatures) -> torch.Tensor:
        """(V, J) logits of P(joint influences vertex); geodesic selection only."""
        if self.probability is None:
            raise ValueError("a knn-selection model has no bone probability module")
        return self.probability(pair_features(f).to(self.device))

    def select(self, f: SkinFeatures, logits: torch.Tensor | None = None) -> np.ndarray:
        """(V, k) selected joints per vertex: top-k probabilities, or the k nearest handles."""
        if self.config.selection == "knn":
            return top_k_joints(f.euclidean(), self.config.k, largest=False)
        if logits is None:
            logits = self.influence_logits(f)
        return top_k_joints(logits.detach(), self.config.k)

    @torch.no_grad()
    def _screened_select(self, f: SkinFeatures) -> np.ndarray:
        """:meth:`select` for geodesic selection, with float32 logits for few pairs only.

        :meth:`BoneProbabilityModule.screen` scores all V x J pairs (bfloat16). Taking it to
        be within ``m = SCREEN_MARGIN`` of the float32 logit, a pair screened more than
        ``2m`` below its vertex's k-th best cannot be in the float32 top k, and a pair more
        than ``2m`` from every other one has a known rank among them; only the rest are
        scored in float32, so the top k, best first, are those of the float32 logits. Should
        the screen miss a float32 logit by more than ``m / 2``, or the CPU lack native
        bfloat16 (or the model not be on the CPU), every pair is scored in float32
        (:meth:`select`).

        Parameters
        ----------
        f : SkinFeatures
            V vertices, J joints.

        Returns
        -------
        (V, min(k, J)) int64 array of joint indices, best first
        """
        k = min(self.config.k, f.n_joints)
        if k == f.n_joints or self.device.type != "cpu" or not _fast_bfloat16():
            return self.select(f)
        probability = self.probability
        if probability is None:
            raise ValueError("a knn-selection model has no bone probability module")
        pairs = pair_features(f)  # (V, J, F)
        screen, order = torch.sort(probability.screen(pairs), dim=1, descending=True)
        near = screen >= screen[:, k - 1 : k] - 2 * SCREEN_MARGIN  # holds the float32 top k
        close = screen[:, :-1] - screen[:, 1:] <= 2 * SCREEN_MARGIN  # (V, J - 1) neighbours
        unsure = torch.zeros_like(near)
        unsure[:, 1:] = close
        unsure[:, :-1] |= close
        rows, cols = torch.nonzero(unsure & near, as_tuple=True)
        key = screen.masked_fill(~near, -torch.inf)  # (V, J), in screen order
        if len(rows):
            exact = probability(pairs[rows, order[rows, cols]])
            if (exact - key[rows, cols]).abs().max() > SCREEN_MARGIN / 2:
                return self.select(f)
            key[rows, cols] = exact
        return torch.gather(order, 1, torch.topk(key, k, dim=1).indices).numpy()

    def log_weights(self, f: SkinFeatures, selected: np.ndarray) -> torch.Tensor:
        """(V, k) log-weights over the selected joints (with a heat prior: ``f.heat``'s
        at those joints as input and prior logits; ``ValueError`` when ``f`` lacks them)."""
        pairs = weight_features(f, selected)
        prior = None
        if self.config.heat_prior:
            if f.heat is None:
                raise ValueError(
                    "this skinning model corrects bone heat: compute its features with "
                    "heat=True (compute_features, welded_features)"
                )
            heat = torch.gather(
                torch.from_numpy(np.asarray(f.heat, dtype=np.float32)),
                1,
                torch.as_tensor(np.asarray(selected), dtype=torch.int64),
            )  # (V, k)
            pairs = torch.cat([pairs, heat[..., None]], dim=2)
            prior = torch.log(heat + HEAT_EPS).to(self.device)
        pairs = pairs.to(self.device)
        mask = torch.ones(selected.shape, dtype=torch.bool, device=self.device)
        return self.weights(pairs, mask, prior)

    @torch.no_grad()
    def predict(
        self, f: SkinFeatures, chunk: int | None = None, selected: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """Skinning weights of a whole character.

        Parameters
        ----------
        f : SkinFeatures
            V vertices, J joints.
        chunk : int, optional
            Vertices per forward pass (bounds memory). By default 128 on one torch thread
            (the fastest on bench rig's mesh) and 2048 on more, where small matrices cost
            more in thread hand-offs than in arithmetic.
        selected : (V, k) int array, optional
            Joints to weight for each vertex instead of the model's own selection (``bench
            selection`` scores a predictor behind another selection rule this way).

        Returns
        -------
        weights : (V, J) float64
            Non-negative rows summing to 1, zero outside each vertex's selection.
        selected : (V, k) int64
            The selected joints.
        """
        if chunk is None:
            chunk = 128 if torch.get_num_threads() == 1 else 2048
        if int(chunk) != chunk or chunk < 1:
            raise ValueError(f"chunk must be a whole number >= 1, got {chunk}")
        if selected is not None:
            selected = np.asarray(selected)
            if selected.ndim != 2 or len(selected) != f.n_vertices:
                raise ValueError(
                    f"selected must be ({f.n_vertices}, k) joint indices, got shape {selected.shape}"
                )
            if selected.size and (selected.min() < 0 or selected.max() >= f.n_joints):
                raise ValueError(f"selected holds joint indices outside 0..{f.n_joints - 1}")
        was_training = self.training
        self.eval()
        out = np.zeros((f.n_vertices, f.n_joints))
        sel_all = []
        for start in range(0, f.n_vertices, chunk):
            idx = np.arange(start, min(start + chunk, f.n_vertices))
            part = f.subset(idx)
            if selected is not None:
                sel = np.asarray(selected[idx], dtype=np.int64)
            elif self.probability is not None:
                sel = self._screened_select(part)
            else:
                sel = self.select(part)
            w = self.log_weights(part, sel).exp().double().cpu().numpy()
            w /= w.sum(axis=1, keepdims=True)
            rows = out[idx]
            np.put_along_axis(rows, sel, w, axis=1)
            out[idx] = rows
            sel_all.append(sel)
        self.train(was_training)
        return out, np.concatenate(sel_all)
