"""Training the skinning networks on the zoo (CPU, torch).

One step takes one training character and a random batch of its vertices:

- ``selection="geodesic"``: the bone probability module scores all (vertex, joint) pairs,
  ``L_S`` = binary cross-entropy against the influence labels (ground-truth weight
  ``>= 0.05``, DESIGN §7); the k most probable joints (detached) feed the weight predictor;
- ``selection="knn"``: the k Euclidean-nearest handles feed the same weight predictor;
- ``L_D`` = KL(ground truth || predicted) over the selected joints, the ground truth
  renormalized over the selection (a vertex whose selection holds no ground-truth weight at
  all is left out of ``L_D``; the binding error of the evaluation counts those misses);
- loss = ``L_S + L_D`` (the paper's stage-3 loss; ``L_D`` alone for knn).

Features are computed once per character and cached on disk
(:func:`~.features.cached_zoo_features`), so later epochs and later runs only read them.

Explained in lesson 05.
"""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
import torch
from tqdm.auto import tqdm

from .. import zoo
from ..character import INFLUENCE_THRESHOLD
from ..paths import REPO_ROOT
from ..runs import warmup_cosine
from ..zoo.knobs import knob_suffix
from .evaluation import binding_error
from .features import END_JOINTS, SkinFeatures, cached_zoo_features, end_joints_suffix
from .metrics import mean_metrics, skinning_metrics
from .model import SkinningConfig, SkinningModel

#: Default cache of per-character features (ignored by git).
DEFAULT_CACHE = REPO_ROOT / ".cache" / "skinning_features"


@dataclass(frozen=True)
class TrainConfig:
    """How to train a skinning model.

    Attributes
    ----------
    model : SkinningConfig
    n_characters : int
        Training characters: character ``i`` is zoo family ``FAMILIES[i % n_families]``
        with seed ``seed_start + i``.
    seed_start : int
    n_validation : int
        Validation characters (seeds from ``zoo.VAL_SEED_START``), scored at the end.
    steps : int
        Optimizer steps (one character, ``batch_vertices`` vertices each).
    batch_vertices : int
    lr : float
        Adam learning rate (cosine decay to 10 % of it).
    weight_decay : float
    max_vertices : int
        Vertices kept per training character in the cache.
    seed : int
        Torch and sampling seed.
    families : tuple of str
        Zoo families; all of them when empty.
    pose, detail, shape : str
        The zoo characters' pose (``rest`` or ``contact``), detail (``base`` or
        ``dense``) and shape (``base`` or ``varied``), for training and validation alike.
    settings : tuple of (pose, detail) pairs
        A mix instead: training and validation character ``i`` takes
        ``settings[i % len(settings)]`` (``pose`` and ``detail`` are then unused; ``shape``
        applies to all). Empty: no mix. :data:`MIX` is every setting of the zoo.
    end_joints : str
        ``keep`` the zoo's end joints, ``drop`` them (the character skinned as artists
        export rigs, :meth:`~autoconnect_lite.character.Character.without_end_joints`), or
        ``mix``: kept in even rounds of the families, dropped in odd ones (characters ``i``
        with ``i // n_families`` odd), for training and validation alike.
    """

    model: SkinningConfig = field(default_factory=SkinningConfig)
    n_characters: int = 200
    seed_start: int = 0
    n_validation: int = 16
    steps: int = 3000
    batch_vertices: int = 1024
    lr: float = 1e-3
    weight_decay: float = 1e-5
    max_vertices: int = 3000
    seed: int = 0
    families: tuple[str, ...] = ()
    pose: str = "rest"
    detail: str = "base"
    shape: str = "base"
    settings: tuple[tuple[str, str], ...] = ()
    end_joints: str = "keep"

    def __post_init__(self):
        if self.end_joints not in END_JOINT_CHOICES:
            raise ValueError(
                f"end_joints must be one of {END_JOINT_CHOICES}, got {self.end_joints!r}"
            )

    def to_dict(self) -> dict:
        d = asdict(self)
        d["families"] = list(self.families)
        d["settings"] = [list(pair) for pair in self.settings]
        return d

    def setting(self, i: int) -> tuple[str, str]:
        """(pose, detail) of training or validation character ``i``."""
        if self.settings:
            return self.settings[i % len(self.settings)]
        return self.pose, self.detail

    def ends(self, i: int, n_families: int) -> str:
        """``keep`` or ``drop``: the end joints of training or validation character ``i``."""
        if self.end_joints == "mix":
            return ("keep", "drop")[(i // n_families) % 2]
        return self.end_joints


#: The values of :attr:`TrainConfig.end_joints`.
END_JOINT_CHOICES = (*END_JOINTS, "mix")

#: Every (pose, detail) setting of the zoo, the mix of ``train-skin --mix``.
MIX = tuple((pose, detail) for detail in zoo.DETAILS for pose in zoo.POSES)


def _characters(
    cfg: TrainConfig, count: int, seed_start: int
) -> list[tuple[str, int, str, str, str]]:
    families = tuple(cfg.families) or tuple(zoo.FAMILIES)
    unknown = sorted(set(families) - set(zoo.FAMILIES))
    if unknown:
        raise ValueError(
            f"unknown zoo families: {', '.join(unknown)} (known: {', '.join(zoo.FAMILIES)})"
        )
    pairs = zoo.character_specs(count, seed_start, families)
    zoo.check_training_seeds([s for _, s in pairs])
    return [
        (fam, seed, *cfg.setting(i), cfg.ends(i, len(families)))
        for i, (fam, seed) in enumerate(pairs)
    ]


def training_characters(cfg: TrainConfig) -> list[tuple[str, int, str, str, str]]:
    """(family, seed, pose, detail, end joints) of the training characters; refuses
    test-split seeds."""
    return _characters(cfg, cfg.n_characters, cfg.seed_start)


def validation_characters(cfg: TrainConfig) -> list[tuple[str, int, str, str, str]]:
    """(family, seed, pose, detail, end joints) of the validation characters (seeds from
    ``zoo.VAL_SEED_START``)."""
    return _characters(cfg, cfg.n_validation, zoo.VAL_SEED_START)


def step_losses(model: SkinningModel, f: SkinFeatures, gt: np.ndarray) -> dict[str, torch.Tensor]:
    """The losses of one batch of vertices.

    Parameters
    ----------
    model : SkinningModel
    f : SkinFeatures
        A batch of B vertices of one character.
    gt : (B, J) array
        Their ground-truth weights.

    Returns
    -------
    dict
        ``loss`` (to minimize), ``kl`` and, for geodesic selection, ``bce``.
    """
    gt_t = torch.as_tensor(np.asarray(gt, dtype=np.float32)).to(model.device)
    out = {}
    logits = None
    if model.config.selection == "geodesic":
        logits = model.influence_logits(f)
        labels = (gt_t >= INFLUENCE_THRESHOLD).float()
        out["bce"] = torch.nn.functional.binary_cross_entropy_with_logits(logits, labels)
    sel = model.select(f, logits)
    logw = model.log_weights(f, sel)
    q = torch.gather(gt_t, 1, torch.as_tensor(sel, device=model.device))
    mass = q.sum(dim=1)
    keep = mass > 1e-6
    q = q[keep] / mass[keep, None]
    kl = (q * (torch.log(q.clamp_min(1e-12)) - logw[keep])).sum(dim=1)
    out["kl"] = kl.mean() if len(kl) else logw.sum() * 0.0
    out["loss"] = out["kl"] + out.get("bce", 0.0)
    return out


def evaluate_features(model: SkinningModel, items) -> dict[str, float]:
    """Mean DESIGN §7 metrics and binding error over (features, gt weights) items."""
    rows, missed = [], []
    for f, gt in items:
        pred, sel = model.predict(f)
        rows.append(skinning_metrics(pred, gt, f.positions, f.skeleton()))
        missed.append(binding_error(sel, gt))
    out = mean_metrics(rows).as_dict()
    out["binding_error"] = float(np.mean(missed))
    return out


def load_training_set(
    characters,
    resolution: int,
    cache_dir: Path | None,
    max_vertices: int | None,
    desc: str = "features",
    shape: str = "base",
    heat: bool = False,
):
    """[(features, gt weights)] of zoo characters given as (family, seed, pose, detail,
    end joints), computed once and cached on disk (with bone heat when ``heat``)."""
    return [
        cached_zoo_features(
            fam, seed, resolution, cache_dir, max_vertices, pose, detail, shape, ends, heat
        )
        for fam, seed, pose, detail, ends in tqdm(characters, desc=desc, leave=False)
    ]


def train_skinning(
    cfg: TrainConfig,
    cache_dir: Path | None = DEFAULT_CACHE,
    progress: bool = True,
    data=None,
    device="cpu",
) -> tuple[SkinningModel, dict]:
    """Train a skinning model.

    Parameters
    ----------
    cfg : TrainConfig
    cache_dir : Path or None
        Feature cache (``None``: compute in memory only).
    progress : bool
        Show tqdm bars.
    data : list of (SkinFeatures, (V, J) array), optional
        Training items to use instead of the zoo characters of ``cfg`` (for tests and
        lessons on hand-made characters); no validation is run then.
    device : str or torch.device
        Where the networks train (features are computed on the CPU and moved there).

    Returns
    -------
    model : SkinningModel
        Trained, in eval mode.
    log : dict
        ``steps``, ``seconds``, ``final_losses`` (mean of the last 10 % of steps),
        ``validation`` (DESIGN §7 metrics + binding error on the validation characters,
        when run) and the configs.
    """
    torch.manual_seed(cfg.seed)
    rng = np.random.default_rng(cfg.seed)
    t0 = time.perf_counter()
    if data is None:
        items = load_training_set(
            training_characters(cfg),
            cfg.model.resolution,
            cache_dir,
            cfg.max_vertices,
            "training features",
            cfg.shape,
            cfg.model.heat_prior,
        )
    else:
        items = list(data)
    if not items:
        raise ValueError("no training characters")
    t_features = time.perf_counter() - t0
    model = SkinningModel(cfg.model).to(device)
    opt = torch.optim.Adam(model.parameters(), lr=cfg.lr, weight_decay=cfg.weight_decay)
    # cosine from lr down to lr / 10 over the run, no warm-up
    sched = torch.optim.lr_scheduler.LambdaLR(
        opt, lambda s: warmup_cosine(s, 1.0, 0.1, warmup=0, total=cfg.steps)
    )
    history: list[dict[str, float]] = []
    order = rng.permutation(len(items))
    bar = tqdm(range(cfg.steps), desc=f"train-skin ({cfg.model.selection})", disable=not progress)
    model.train()
    for step in bar:
        f, gt = items[order[step % len(items)]]
        if step % len(items) == len(items) - 1:
            order = rng.permutation(len(items))
        n = min(cfg.batch_vertices, f.n_vertices)
        idx = np.sort(rng.choice(f.n_vertices, n, replace=False))
        losses = step_losses(model, f.subset(idx), gt[idx])
        opt.zero_grad()
        losses["loss"].backward()
        opt.step()
        sched.step()
        history.append({k: float(v.detach()) for k, v in losses.items()})
        if step % 20 == 0:
            bar.set_postfix({k: f"{v:.4f}" for k, v in history[-1].items()})
    model.eval()
    tail = history[-max(1, len(history) // 10) :] if history else []
    log = {
        "steps": cfg.steps,
        "seconds": round(time.perf_counter() - t0, 1),
        "feature_seconds": round(t_features, 1),
        "n_training_characters": len(items),
        "final_losses": {
            k: float(np.mean([h[k] for h in tail])) for k in (tail[0] if tail else {})
        },
        "train_config": cfg.to_dict(),
    }
    if data is None and cfg.n_validation:
        val = load_training_set(
            validation_characters(cfg),
            cfg.model.resolution,
            cache_dir,
            None,
            "validation features",
            cfg.shape,
            cfg.model.heat_prior,
        )
        log["validation"] = evaluate_features(model, val)
        log["validation_characters"] = [
            f"{fam}/{seed}"
            + (knob_suffix(pose, detail, cfg.shape) + end_joints_suffix(ends)).replace("_", "/")
            for fam, seed, pose, detail, ends in validation_characters(cfg)
        ]
    log["seconds"] = round(time.perf_counter() - t0, 1)
    return model, log
