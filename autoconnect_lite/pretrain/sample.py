"""Generating skeletons with a RigFormer: greedy, temperature and top-p sampling, batches
of candidates, a key/value cache, and grammar-constrained decoding.

Constrained decoding feeds every sequence's tokens to the Auto-Connect grammar (the
:class:`~autoconnect_lite.tokenizer.BatchedGrammar` of the whole batch, tensors on the
model's device, so the loop never copies a token to the host) and sets the logits of the
tokens the grammar forbids to minus infinity before choosing, so every finished sequence decodes
to a connected tree (the grammar's length budget, the model's ``max_len``, forces it to
close in time). With ``constrained=False`` the model writes what it likes and the strict
decoder decides whether the result is a skeleton at all.

Explained in lesson 02.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import torch
from tqdm.auto import tqdm

from ..model.config import density_index
from ..model.likelihood import sequence_log_likelihoods
from ..scoring.medial import medial_distance, medial_points
from ..scoring.reports import Report, skeleton_report_row
from ..scoring.surface import SurfaceField, outside_rate
from ..skeleton import Skeleton
from ..tokenizer import (
    BatchedGrammar,
    TokenizationError,
    Tokenizer,
    make_tokenizer,
    strip_padding,
)
from ..zoo import character_specs, make_character
from .data import sample_surface
from .density import character_at_density
from .refine import REFINEMENTS, refine_with_field


@dataclass(frozen=True)
class SamplingOptions:
    """How to choose each token.

    Attributes
    ----------
    temperature : float
        0 = greedy (argmax); otherwise logits are divided by it before sampling.
    top_p : float
        Nucleus sampling: keep the smallest set of tokens whose probability reaches top_p.
    constrained : bool
        Mask the logits with the grammar (Auto-Connect only).
    use_cache : bool
        Reuse self-attention keys/values (one position per step) instead of re-running the
        whole prefix every step. Same result, much faster.
    max_length : int or None
        Most tokens per sequence, BOS and EOS included (default: the model's ``max_len``).
    density : str
        The joint density asked for (:data:`~autoconnect_lite.model.config.DENSITIES`):
        ``standard``, or ``coarse`` / ``digits`` from a model with a density condition.
    """

    temperature: float = 0.0
    top_p: float = 1.0
    constrained: bool = True
    use_cache: bool = True
    max_length: int | None = None
    density: str = "standard"

    def __post_init__(self):
        if not (np.isfinite(self.temperature) and self.temperature >= 0):
            raise ValueError(f"temperature must be >= 0, got {self.temperature}")
        if not 0 < self.top_p <= 1:
            raise ValueError(f"top_p must be in (0, 1], got {self.top_p}")
        if self.max_length is not None and self.max_length < 6:
            raise ValueError(f"max_length must be at least 6 tokens, got {self.max_length}")
        density_index(self.density)


@dataclass
class Prediction:
    """One generated sequence.

    Attributes
    ----------
    tokens : list of int
        BOS ... EOS (or up to the length limit when it never closed).
    skeleton : Skeleton or None
        The strict decoding, ``None`` when the sequence is not a valid tree.
    error : str or None
        Why strict decoding failed.
    repairs : str or None
        Baseline (MagicArticulate) decoders only: what the decoder had to repair to make a
        tree of the tokens (``None`` when nothing): the written bones were not a connected
        tree.
    """

    tokens: list
    skeleton: Skeleton | None
    error: str | None = None
    repairs: str | None = None

    @property
    def is_tree(self) -> bool:
        """The tokens spelled a connected tree as written (valid and unrepaired)."""
        return self.skeleton is not None and self.repairs is None

    @property
    def valid(self) -> bool:
        return self.skeleton is not None


def shape_points(mesh, n_points: int, seed: int = 0) -> np.ndarray:
    """(n_points, 6) float32 surface points with normals of a (normalized) mesh."""
    p, n, _ = sample_surface(mesh, n_points, np.random.default_rng(seed))
    return np.concatenate([p, n], axis=1).astype(np.float32)


def nucleus_mask(probs: torch.Tensor, top_p: float) -> torch.Tensor:
    """The tokens top-p (nucleus) sampling keeps.

    The smallest set of tokens, most probable first, whose probabilities sum to at least
    ``top_p``: a token is kept when the mass of the tokens more probable than it is still
    below ``top_p``. ``top_p >= 1`` keeps every token.

    Parameters
    ----------
    probs : (..., V) float tensor
        Probabilities over the vocabulary (each row sums to 1).
    top_p : float
        In (0, 1].

    Returns
    -------
    (..., V) bool tensor
        True on the kept tokens.

    Explained in lesson 02.
    """
    if top_p >= 1:
        return torch.ones_like(probs, dtype=torch.bool)
    sorted_p, order = probs.sort(dim=-1, descending=True)
    before = sorted_p.cumsum(dim=-1) - sorted_p  # mass strictly above each token
    return torch.zeros_like(probs, dtype=torch.bool).scatter(-1, order, before < top_p)


def next_token_distribution(
    logits: torch.Tensor, allowed: torch.Tensor, temperature: float, top_p: float = 1.0
) -> torch.Tensor:
    """The grammar-masked sampling step: the distribution the next token is drawn from.

    The logits of the tokens the grammar forbids become minus infinity; greedy decoding
    (``temperature`` 0) puts all the mass on the most probable allowed token; otherwise the
    softmax of ``logits / temperature`` over the allowed tokens, cut to the top-p nucleus
    (:func:`nucleus_mask`) and renormalized.

    Parameters
    ----------
    logits : (B, V) float tensor
        The model's logits for the next token of B sequences.
    allowed : (B, V) bool tensor
        True on the tokens the grammar allows (all True when decoding unconstrained).
    temperature : float
        >= 0.
    top_p : float
        In (0, 1].

    Returns
    -------
    (B, V) float tensor
        Rows summing to 1, zero on forbidden tokens (one-hot when greedy).

    Explained in lesson 02 (its exercise: the sampler then runs the student's step).
    """
    logits = logits.masked_fill(~allowed, float("-inf"))
    if temperature == 0:
        return torch.nn.functional.one_hot(logits.argmax(dim=-1), logits.shape[-1]).to(logits.dtype)
    probs = torch.softmax(logits / temperature, dim=-1)
    if top_p < 1:
        probs = probs.masked_fill(~nucleus_mask(probs, top_p), 0.0)
        probs = probs / probs.sum(dim=-1, keepdim=True)
    return probs


def _draw(probs: torch.Tensor, temperature: float, generator) -> torch.Tensor:
    """(B, V) next-token distributions -> (B,) chosen ids (the most probable when greedy)."""
    if temperature == 0:
        return probs.argmax(dim=-1)
    return torch.multinomial(probs, 1, generator=generator).squeeze(-1)


class _cpu_threads:
    """Context manager: run torch on ``n`` CPU threads, restoring the count afterwards.

    Generation feeds one position per step; for such small matrices extra threads only
    add synchronization (on a busy 2-core machine a step can be 30x slower with 2 threads).
    """

    def __init__(self, n: int, device: torch.device):
        self.n = n if device.type == "cpu" else None

    def __enter__(self):
        self.old = torch.get_num_threads()
        if self.n is not None:
            torch.set_num_threads(self.n)

    def __exit__(self, *exc):
        torch.set_num_threads(self.old)


def generate(
    model,
    points,
    n_candidates: int = 1,
    options: SamplingOptions | None = None,
    seed: int = 0,
    tokenizer=None,
    step=None,
) -> list[list[int]]:
    """Write token sequences for one or more shapes.

    Parameters
    ----------
    model : RigFormer
    points : (N, 6) or (S, N, 6) array or tensor
        Surface points with normals of one shape or S shapes (normalized frame).
    n_candidates : int
        Sequences per shape (candidates of shape s are rows ``s * n_candidates + k``).
    options : SamplingOptions
    seed : int
        Seed of the sampling (unused when greedy).
    tokenizer : optional
        Defaults to the tokenizer of the model's config.
    step : callable, optional
        ``step(logits, allowed, temperature, top_p) -> (B, V) probabilities``, the sampling
        step (lesson 02 passes the student's); by default :func:`next_token_distribution`.
        The token is the most probable one when greedy, else drawn from it.

    Returns
    -------
    list of S * n_candidates token lists, each starting with BOS; finished ones end with EOS.
    """
    options = options or SamplingOptions()
    cfg = model.config
    tokenizer = tokenizer or make_tokenizer(cfg.tokenizer, cfg.bits)
    if options.constrained and not cfg.has_grammar:
        raise ValueError(
            f"constrained decoding needs the Auto-Connect grammar; this model writes "
            f"{cfg.tokenizer!r} tokens (use constrained=False)"
        )
    if n_candidates < 1:
        raise ValueError(f"n_candidates must be >= 1, got {n_candidates}")
    pts = torch.as_tensor(np.asarray(points, dtype=np.float32))
    if pts.ndim == 2:
        pts = pts.unsqueeze(0)
    if pts.ndim != 3 or pts.shape[-1] != 6:
        raise ValueError(f"points must have shape (N, 6) or (S, N, 6), got {tuple(pts.shape)}")
    device = next(model.parameters()).device
    with _cpu_threads(1, device), torch.no_grad():
        return _generate(model, pts.to(device), n_candidates, options, seed, tokenizer, step)


#: Steps between the decoding loop's checks that every sequence has ended, on a GPU (each
#: check reads one flag on the host, which waits for the queued steps; on the CPU there is
#: nothing to wait for, so it checks every step).
DEVICE_CHECK_EVERY = 16


def _generate(
    model, pts, n_candidates, options, seed, tokenizer: Tokenizer, step=None
) -> list[list[int]]:
    cfg = model.config
    device = pts.device
    max_length = min(options.max_length or cfg.max_len, cfg.max_len)
    was_training = model.training
    model.eval()
    latents = model.encode(pts).repeat_interleave(n_candidates, dim=0)
    b = latents.shape[0]
    density = model.density_indices(options.density, b)
    state = model.start(latents, use_cache=options.use_cache, density=density)
    generator = torch.Generator(device=device).manual_seed(int(seed))
    # the grammar (or, unconstrained, only the level rule) as (B,) tensors on the device, so
    # the loop never copies a token to the host
    grammar = BatchedGrammar(
        tokenizer, b, device, constrained=options.constrained, max_length=max_length
    )
    tokens = torch.full((b, max_length), tokenizer.PAD, dtype=torch.long, device=device)
    levels = torch.zeros((b, max_length), dtype=torch.long, device=device)
    tokens[:, 0] = tokenizer.BOS
    grammar.feed(tokens[:, 0])
    check_every = 1 if device.type == "cpu" else DEVICE_CHECK_EVERY
    step = step or next_token_distribution
    end = max_length
    for t in range(1, max_length):
        if options.use_cache:
            logits = model.decode(tokens[:, t - 1 : t], levels[:, t - 1 : t], state)[:, -1]
        else:
            logits = model.decode(tokens[:, :t], levels[:, :t], state)[:, -1]
        logits = logits.float()
        if options.constrained:
            allowed = grammar.allowed_mask()
        else:
            allowed = torch.ones_like(logits, dtype=torch.bool)
        probs = step(logits, allowed, options.temperature, options.top_p)
        chosen = torch.where(
            grammar.done, tokenizer.PAD, _draw(probs, options.temperature, generator)
        )
        levels[:, t] = grammar.feed(chosen)
        tokens[:, t] = chosen
        if t % check_every == 0 and bool(grammar.done.all()):
            end = t + 1
            break
    model.train(was_training)
    return [strip_padding(row, tokenizer.PAD) for row in tokens[:, :end].tolist()]


def decode_prediction(tokens: list[int], tokenizer: Tokenizer) -> Prediction:
    """Strictly decode one generated sequence into a :class:`Prediction`.

    Baseline tokenizers repair what they can (merging endpoints, attaching loose pieces);
    their repairs are recorded in :attr:`Prediction.repairs`.
    """
    try:
        if hasattr(tokenizer, "decode_with_report"):
            skeleton, report = tokenizer.decode_with_report(tokens)
            return Prediction(
                tokens, skeleton, repairs=report.summary() if report.repaired else None
            )
        return Prediction(tokens, tokenizer.decode(tokens))
    except TokenizationError as exc:
        return Prediction(tokens, None, str(exc))


def predict_skeletons(
    model,
    points,
    n_candidates: int = 1,
    options: SamplingOptions | None = None,
    seed: int = 0,
    step=None,
) -> list[Prediction]:
    """:func:`generate` (``step``: its sampling step), then strict decoding of every
    sequence (normalized frame)."""
    tokenizer = make_tokenizer(model.config.tokenizer, model.config.bits)
    seqs = generate(model, points, n_candidates, options, seed, tokenizer, step)
    return [decode_prediction(s, tokenizer) for s in seqs]


def predict_character(
    model, mesh, n_candidates: int = 1, options: SamplingOptions | None = None, seed: int = 0
) -> list[Prediction]:
    """Skeletons for a mesh already in the normalized frame (DESIGN §1).

    Samples ``model.config.n_points`` surface points (seeded by ``seed``) and generates.
    """
    pts = shape_points(mesh, model.config.n_points, seed)
    return predict_skeletons(model, pts, n_candidates, options, seed)


#: How a candidate is kept among N (``rig --chooser``): ``likelihood``, the highest mean
#: log-probability per token under the model; ``implicit_reward``, the highest DPO implicit
#: reward ``beta * (log pi(y) - log pi_ref(y))`` of a DPO-trained model against the checkpoint
#: it started from (DESIGN §6; ``beta`` scales every candidate alike, so the log-ratio ranks);
#: ``medial``, the one whose bones follow the mesh's medial axis most closely
#: (:func:`autoconnect_lite.scoring.medial.medial_distance`, read from the mesh alone).
CHOOSERS = ("likelihood", "implicit_reward", "medial")


def choose_candidate(
    model,
    points: np.ndarray,
    token_lists,
    skeletons,
    reference=None,
    density: str = "standard",
    medial: np.ndarray | None = None,
) -> tuple[int, np.ndarray]:
    """The candidate kept: the most likely, the highest implicit reward, or the one whose
    bones follow the mesh's medial axis most closely.

    Parameters
    ----------
    model : RigFormer
    points : (N, 6) float array
        The shape condition the candidates were generated from.
    token_lists : list of K token sequences (BOS ... EOS)
    skeletons : list of K Skeleton or None
        Their decodings; ``None`` candidates are never chosen.
    reference : RigFormer, optional
        The DPO reference (the checkpoint ``model`` was post-trained from). Without it each
        candidate scores its mean log-probability per token (``likelihood``); with it, the
        summed log-ratio ``log pi(y) - log pi_ref(y)`` (``implicit_reward``: DPO's implicit
        reward over beta).
    density : str
        The joint density the candidates were generated at (their condition).
    medial : (M, 3) float array, optional
        The mesh's medial points (:func:`~autoconnect_lite.scoring.medial.medial_points`,
        normalized frame). With them each candidate scores minus its
        :func:`~autoconnect_lite.scoring.medial.medial_distance` (``medial``); not with a
        ``reference``.

    Returns
    -------
    chosen : int
        Index of the highest score among decodable candidates.
    scores : (K,) float64 array
        The scores (``-inf`` where the skeleton is ``None``).

    Raises
    ------
    RuntimeError
        When no candidate decodes to a skeleton.

    Explained in lessons 04 and 06.
    """
    if medial is not None and reference is not None:
        raise ValueError("choose by the medial axis or by the implicit reward, not both")
    if medial is not None:
        scores = np.array(
            [-np.inf if s is None else -medial_distance(s, medial) for s in skeletons], np.float64
        )
    elif reference is None:
        scores = np.asarray(
            sequence_log_likelihoods(model, points, token_lists, per_token=True, density=density),
            dtype=np.float64,
        )
    else:
        policy = np.asarray(
            sequence_log_likelihoods(model, points, token_lists, density=density), np.float64
        )
        ref = np.asarray(
            sequence_log_likelihoods(reference, points, token_lists, density=density), np.float64
        )
        scores = policy - ref
    scores[[s is None for s in skeletons]] = -np.inf
    if not np.isfinite(scores).any():
        raise RuntimeError(
            f"none of the {len(skeletons)} candidates is a valid skeleton "
            "(they never closed within the model's length limit)"
        )
    return int(np.argmax(scores)), scores


def evaluate_predictions(predictions, ground_truths) -> dict[str, float]:
    """Mean rig metrics (DESIGN §4-§5) of predictions against their ground truths.

    Parameters
    ----------
    predictions : list of Prediction
    ground_truths : list of Skeleton

    Returns
    -------
    dict: the means of :func:`autoconnect_lite.scoring.reports.skeleton_report_row` (raw metrics
    over the valid predictions, reward parts over all), ``valid_rate`` and ``mean_tokens``.
    """
    report = Report("predictions")
    for i, (pred, gt) in enumerate(zip(predictions, ground_truths, strict=True)):
        report.add(str(i), skeleton_report_row(pred.skeleton, gt))
    summary = report.summary({"mean_tokens": float(np.mean([len(p.tokens) for p in predictions]))})
    return {k: v for k, v in summary.items() if not isinstance(v, str)}  # all numbers here


def predict_chosen(
    model,
    points,
    candidates: int,
    sampled: SamplingOptions,
    seed: int = 0,
    reference=None,
    medial=None,
) -> list[Prediction]:
    """One prediction per shape, chosen as ``rig`` chooses: a greedy candidate and
    ``candidates - 1`` sampled ones, the one :func:`choose_candidate` keeps (the most likely
    per token; with a DPO ``reference`` the highest implicit reward; with ``medial`` points
    the closest to the medial axis).

    Parameters
    ----------
    model : RigFormer
    points : (S, N, 6) array
    candidates : int
        Candidates per shape (1: greedy only).
    sampled : SamplingOptions
        How candidates 1 ... N-1 are sampled.
    seed : int
    reference : RigFormer, optional
        The DPO reference of ``model`` (choose by implicit reward).
    medial : sequence of S (M_s, 3) arrays, optional
        Each shape's medial points (choose by the medial axis).

    Returns
    -------
    list of S Prediction
    """
    first_options = SamplingOptions(constrained=sampled.constrained, density=sampled.density)
    greedy = predict_skeletons(model, points, 1, first_options)
    if candidates == 1:
        return greedy
    others = predict_skeletons(model, points, candidates - 1, sampled, seed)
    chosen = []
    for s, first in enumerate(greedy):
        preds = [first, *others[s * (candidates - 1) : (s + 1) * (candidates - 1)]]
        if not any(p.valid for p in preds):
            chosen.append(first)
            continue
        i, _ = choose_candidate(
            model,
            points[s],
            [p.tokens for p in preds],
            [p.skeleton if p.valid else None for p in preds],
            reference,
            density=sampled.density,
            medial=None if medial is None else medial[s],
        )
        chosen.append(preds[i])
    return chosen


def evaluate_on_zoo(
    model,
    seed_start: int,
    count: int,
    options: SamplingOptions | None = None,
    refine="none",
    **knobs,
):
    """Predict and score zoo characters ``(FAMILIES[i % F], seed_start + i)`` under one
    joint refinement: :func:`evaluate_refinements_on_zoo` with ``refines=(refine,)``.

    Parameters
    ----------
    model, seed_start, count, options
        As :func:`evaluate_refinements_on_zoo` takes them.
    refine : str
        The joint refinement (default ``"none"``: the model's own joints).
    **knobs
        The other keyword arguments of :func:`evaluate_refinements_on_zoo`: ``batch``,
        ``progress``, ``candidates``, ``shape``, ``families``, ``pose``, ``reference``,
        ``refiner``, ``density``, ``medial``.

    Returns
    -------
    report, extra, predictions
        As :func:`evaluate_refinements_on_zoo` gives them for ``refine``.
    """
    return evaluate_refinements_on_zoo(model, seed_start, count, (refine,), options, **knobs)[
        refine
    ]


def evaluate_refinements_on_zoo(
    model,
    seed_start: int,
    count: int,
    refines: Sequence[str] = ("none",),
    options: SamplingOptions | None = None,
    batch: int = 16,
    progress: bool = True,
    candidates: int = 1,
    shape: str = "base",
    families=None,
    pose: str = "rest",
    reference=None,
    refiner=None,
    density: str | None = None,
    medial: bool = False,
) -> dict[str, tuple[Report, dict[str, float], list[Prediction]]]:
    """Predict zoo characters ``(FAMILIES[i % F], seed_start + i)`` once and score the
    predictions under each joint refinement of ``refines``.

    The characters are of a zoo ``shape`` and ``pose`` (``make_character(..., pose=pose,
    shape=shape)``; ``"contact"`` poses are unlike the rest poses training sees: lesson 07's
    pose-shift test). With a ``density``, the characters are the dense ones with their
    skeletons at that density
    (:func:`~autoconnect_lite.pretrain.density.character_at_density`, rest pose) and the
    model is asked for it (``options.density`` replaced).

    Each character's points are sampled with its own seed, so results are reproducible.
    With ``candidates > 1`` each character gets a greedy candidate and ``candidates - 1``
    drawn with ``options`` (which must then sample), and the model's most likely one per
    token is scored (:func:`predict_chosen`, the ``rig`` command's rule), or with a DPO
    ``reference`` model the one of highest implicit reward (``--chooser implicit_reward``),
    or with ``medial`` the one whose bones follow the mesh's medial axis most closely
    (``--chooser medial``: :func:`~autoconnect_lite.scoring.medial.medial_points` of each
    character's mesh).
    ``families`` (default all) take turns, as in :func:`~autoconnect_lite.zoo.character_specs`.
    Each refinement of ``refines``
    (:data:`~autoconnect_lite.pretrain.refine.REFINEMENTS`: ``"none"``, ``"snap"``,
    ``"center"`` or ``"learned"``, the last with ``refiner``, by default the one trained on
    this model's errors, :func:`~autoconnect_lite.pretrain.joint_refiner.refiner_for`) is
    applied to the same decoded skeletons before they are scored, so the stages differ only
    by the refinement.

    Returns
    -------
    dict of refinement to (report, extra, predictions)
        report : autoconnect_lite.scoring.reports.Report
            One row per character (id ``family/seed``): the rig metrics, ``outside_rate``
            (the share of predicted joints outside the mesh,
            :mod:`autoconnect_lite.scoring.surface`), ``joint_ratio`` (predicted joints over
            true joints), ``joints`` and ``true_joints``.
        extra : dict
            ``mean_tokens``, ``seconds_per_character`` (point sampling and generation, in
            batches of ``batch`` characters; building the zoo characters, refining and
            scoring excluded) and ``not_a_tree_rate`` (outputs that failed to decode or
            needed repairs).
        predictions : list of Prediction
            The decoded predictions, their skeletons refined as that stage does.
    """
    unknown = [r for r in refines if r not in REFINEMENTS]
    if unknown or not refines:
        raise ValueError(f"refine must be one of {REFINEMENTS}, got {list(refines)}")
    if count < 1:
        raise ValueError(f"count must be >= 1, got {count}")
    options = options or SamplingOptions()
    if candidates < 1 or (candidates > 1 and options.temperature == 0):
        raise ValueError(
            f"candidates must be >= 1, and candidates after the first must be sampled "
            f"(temperature > 0); got {candidates} at temperature {options.temperature}"
        )
    if (reference is not None or medial) and candidates == 1:
        raise ValueError("a chooser chooses among candidates: give candidates > 1")
    if density is not None:
        if pose != "rest":
            raise ValueError("the characters at a joint density are in the rest pose")
        options = dataclasses.replace(options, density=density)
    if refiner is None and "learned" in refines:
        from .joint_refiner import refiner_for

        refiner = refiner_for(model)
    specs = character_specs(count, seed_start, families)
    title = f"{model.config.name} on zoo seeds {seed_start}..{seed_start + count - 1}"
    knobs = [f"{shape} shape"] * (shape != "base") + [f"{pose} pose"] * (pose != "rest")
    knobs += [f"{density} density, dense surfaces"] * (density is not None)
    title += f" ({', '.join(knobs)})" if knobs else ""
    stages: dict[str, tuple[Report, list[Prediction]]] = {s: (Report(title), []) for s in refines}
    decoded_all = []
    seconds = 0.0
    with tqdm(total=count, desc="evaluate-rig", disable=not progress) as bar:
        for start in range(0, count, batch):
            chunk = specs[start : start + batch]
            if density is None:
                chars = [make_character(f, s, pose=pose, shape=shape) for f, s in chunk]
            else:
                chars = [character_at_density(f, s, density, shape) for f, s in chunk]
            t0 = time.perf_counter()
            pts = np.stack(
                [
                    shape_points(c.mesh, model.config.n_points, s)
                    for c, (_, s) in zip(chars, chunk, strict=True)
                ]
            )
            if candidates == 1:
                preds = predict_skeletons(model, pts, 1, options)
            else:
                axes = [medial_points(c.mesh) for c in chars] if medial else None
                preds = predict_chosen(
                    model, pts, candidates, options, seed_start + start, reference, axes
                )
            seconds += time.perf_counter() - t0
            for (family, s), c, decoded, points in zip(chunk, chars, preds, pts, strict=True):
                field = SurfaceField.from_mesh(c.mesh)
                for stage, (report, predictions) in stages.items():
                    pred = decoded
                    if pred.skeleton is not None and stage != "none":
                        refined = refine_with_field(pred.skeleton, field, stage, points, refiner)
                        pred = dataclasses.replace(pred, skeleton=refined)
                    report.add(f"{family}/{s}", _zoo_row(pred.skeleton, c.skeleton, field))
                    predictions.append(pred)
                decoded_all.append(decoded)
            bar.update(len(chunk))
    extra = {
        "mean_tokens": float(np.mean([len(p.tokens) for p in decoded_all])),
        "seconds_per_character": seconds / count,
        "not_a_tree_rate": float(np.mean([not p.is_tree for p in decoded_all])),
    }
    return {stage: (report, dict(extra), preds) for stage, (report, preds) in stages.items()}


def _zoo_row(skeleton: Skeleton | None, truth: Skeleton, field: SurfaceField) -> dict:
    """One character's row of :func:`evaluate_refinements_on_zoo`."""
    row = skeleton_report_row(skeleton, truth)
    if skeleton is not None:
        row["outside_rate"] = outside_rate(skeleton.joints, field)
        row["joint_ratio"] = skeleton.n_joints / truth.n_joints
        row["joints"] = float(skeleton.n_joints)
    row["true_joints"] = float(truth.n_joints)
    return row


__all__ = [
    "CHOOSERS",
    "Prediction",
    "SamplingOptions",
    "choose_candidate",
    "decode_prediction",
    "evaluate_on_zoo",
    "evaluate_predictions",
    "evaluate_refinements_on_zoo",
    "generate",
    "nucleus_mask",
    "predict_character",
    "predict_chosen",
    "predict_skeletons",
    "shape_points",
]
