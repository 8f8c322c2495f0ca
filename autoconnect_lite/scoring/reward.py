"""The topology-aware reward of Auto-Connect §3.2 (DESIGN §5), single and batched.

``total = r_cd + r_ted + r_hjs`` on a 5-point scale:

- ``r_cd = Σ_{J2J, J2B, B2B} max(1 - CD / 0.10, 0)`` (spatial accuracy, 3 points),
- ``r_ted = max(0, 1 - TED / (|JP| + |JG|))`` (global structure, 1 point),
- ``r_hjs = HJS`` (local parent-child structure, 1 point).

A prediction that failed to decode (``None``) scores 0 on every part. The ground truth
against itself scores 5.

Scoring several candidates for one input (as DPO does) goes through :class:`RewardModel`,
which prepares the ground truth once (bone samples, KD-trees, ordered tree) and remembers
the tree edit distance of every candidate tree shape it has seen.

Explained in lesson 03.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import asdict, dataclass

import numpy as np
from tqdm.auto import tqdm

from ..skeleton import Skeleton
from . import metrics
from .metrics import DEFAULT_TAU, SkeletonGeometry

#: The Chamfer distance at which a CD term of the reward reaches 0 (10 %).
CD_SCALE = 0.10


@dataclass(frozen=True)
class TopologyReward:
    """A reward and the raw metrics it was computed from.

    Attributes
    ----------
    r_cd : float in [0, 3]
    r_ted : float in [0, 1]
    r_hjs : float in [0, 1]
    total : float in [0, 5]
    cd_j2j, cd_j2b, cd_b2b : float
        Chamfer distances in normalized units (NaN when the prediction is None).
    tree_edit_distance : float
        TED (NaN when the prediction is None).
    hierarchical_jaccard : float
        HJS (NaN when the prediction is None).
    iou, precision, recall : float
        Joint matching scores at the same ``tau`` (NaN when the prediction is None).
    valid : bool
        False when the prediction failed to decode.
    """

    r_cd: float
    r_ted: float
    r_hjs: float
    total: float
    cd_j2j: float
    cd_j2b: float
    cd_b2b: float
    tree_edit_distance: float
    hierarchical_jaccard: float
    iou: float
    precision: float
    recall: float
    valid: bool

    @classmethod
    def failed(cls) -> TopologyReward:
        """The reward of a prediction that failed to decode: every part 0, metrics NaN."""
        nan = math.nan
        return cls(0.0, 0.0, 0.0, 0.0, nan, nan, nan, nan, nan, nan, nan, nan, False)

    def as_dict(self) -> dict[str, float]:
        """Every field as a float (``valid`` as 1.0 or 0.0), keyed as in DESIGN §4–§5."""
        return {k: float(v) for k, v in asdict(self).items()}


def cd_reward(cd: float) -> float:
    """One Chamfer term of the reward: ``max(1 - cd / 0.10, 0)``."""
    return max(1.0 - cd / CD_SCALE, 0.0)


def ted_reward(ted: float, n_pred: int, n_gt: int) -> float:
    """The TED term: ``max(0, 1 - ted / (n_pred + n_gt))``."""
    return max(0.0, 1.0 - ted / (n_pred + n_gt))


class RewardModel:
    """Scores candidate skeletons against one ground truth (DESIGN §5).

    The ground truth's bone samples, KD-trees and ordered tree are built once; tree edit
    distances are remembered per candidate tree shape (candidates of one input often share
    their hierarchy and differ only in positions).

    Parameters
    ----------
    gt : Skeleton
        The ground truth, in the normalized frame.
    tau : float
        Joint matching threshold for HJS (0.05 by default).

    Examples
    --------
    >>> model = RewardModel(gt)                          # doctest: +SKIP
    >>> [r.total for r in model.score_many(candidates)]  # doctest: +SKIP
    """

    def __init__(self, gt: Skeleton, tau: float = DEFAULT_TAU):
        if not isinstance(gt, Skeleton):
            raise ValueError(f"the ground truth must be a Skeleton, got {type(gt).__name__}")
        self.gt = metrics.SkeletonGeometry(gt)
        self.tau = metrics.check_tau(tau)
        _ = self.gt.sample_tree, self.gt.joint_tree, self.gt.shape  # build them now
        self._ted_by_shape: dict[str, int] = {}

    def __call__(self, pred: Skeleton | None) -> TopologyReward:
        """The reward of one candidate (``None`` for one that failed to decode)."""
        if pred is None:
            return TopologyReward.failed()
        if not isinstance(pred, Skeleton):
            raise ValueError(
                f"a candidate must be a Skeleton or None (failed to decode), "
                f"got {type(pred).__name__}"
            )
        p = SkeletonGeometry(pred)
        g = self.gt
        j2j, j2b, b2b = metrics.cd_j2j(p, g), metrics.cd_j2b(p, g), metrics.cd_b2b(p, g)
        ted = self._ted_by_shape.get(p.shape)
        if ted is None:
            ted = self._ted_by_shape[p.shape] = metrics.tree_edit_distance(p, g)
        matching = metrics.joint_matching_scores(p, g, self.tau)
        hjs = metrics.hierarchical_jaccard(p, g, self.tau, matching=matching)
        r_cd = cd_reward(j2j) + cd_reward(j2b) + cd_reward(b2b)
        r_ted = ted_reward(ted, p.n_joints, g.n_joints)
        return TopologyReward(
            r_cd=r_cd,
            r_ted=r_ted,
            r_hjs=hjs,
            total=r_cd + r_ted + hjs,
            cd_j2j=j2j,
            cd_j2b=j2b,
            cd_b2b=b2b,
            tree_edit_distance=float(ted),
            hierarchical_jaccard=hjs,
            iou=matching.iou,
            precision=matching.precision,
            recall=matching.recall,
            valid=True,
        )

    def score_many(
        self, preds: Iterable[Skeleton | None], progress: bool = False
    ) -> list[TopologyReward]:
        """Rewards of many candidates, in order; ``progress`` shows a tqdm bar."""
        preds = list(preds)
        return [self(p) for p in tqdm(preds, desc="rewards", disable=not progress)]

    def totals(self, preds: Iterable[Skeleton | None]) -> np.ndarray:
        """(N,) total rewards of the candidates."""
        return np.asarray([r.total for r in self.score_many(preds)], dtype=np.float64)


def topology_reward(
    pred: Skeleton | None, gt: Skeleton, tau: float = DEFAULT_TAU
) -> TopologyReward:
    """The topology-aware reward of one prediction (DESIGN §5).

    Parameters
    ----------
    pred : Skeleton or None
        The prediction; None (failed to decode) scores 0 on every part.
    gt : Skeleton
        The ground truth.
    tau : float
        Joint matching threshold for HJS.

    Returns
    -------
    TopologyReward
        ``.r_cd .r_ted .r_hjs .total`` and the raw metrics.

    Explained in lesson 03.
    """
    return RewardModel(gt, tau)(pred)


def topology_rewards(
    preds: Iterable[Skeleton | None], gt: Skeleton, tau: float = DEFAULT_TAU
) -> list[TopologyReward]:
    """Rewards of many predictions for one ground truth, preparing the ground truth once.

    Equal, element by element, to ``[topology_reward(p, gt, tau) for p in preds]``.
    """
    return RewardModel(gt, tau).score_many(preds)


def rank_candidates(
    preds: Iterable[Skeleton | None], gt: Skeleton, reward=None
) -> tuple[np.ndarray, np.ndarray]:
    """Candidates for one ground truth, best first by reward.

    Parameters
    ----------
    preds : iterable of N Skeleton or None
    gt : Skeleton
    reward : callable, optional
        ``reward(pred, gt) -> float``, the total to rank by (lesson 03 passes the student's
        reward); by default the topology-aware total (:class:`RewardModel`, the ground
        truth prepared once).

    Returns
    -------
    order : (N,) int64 array
        Candidate indices, the highest reward first (ties in candidate order).
    totals : (N,) float64 array
        Each candidate's reward, in candidate order.

    Explained in lesson 03.
    """
    preds = list(preds)
    if reward is None:
        totals = RewardModel(gt).totals(preds)
    else:
        totals = np.asarray([float(reward(p, gt)) for p in preds], dtype=np.float64)
    return np.argsort(-totals, kind="stable").astype(np.int64), totals
