"""The lessons' exercises: every cell tagged ``exercise`` is a stub its check calls "not
attempted", the solution in ``notebooks/solutions/`` passes it, and typical wrong answers
fail it with the case, the expected and the returned value."""

from __future__ import annotations

import ast
import importlib.util
import json
from pathlib import Path

import numpy as np
import pytest
import torch
import torch.nn.functional as F

from autoconnect_lite import metrics
from autoconnect_lite.exercises import (
    CORRECT,
    NOT_ATTEMPTED,
    WRONG,
    all_exercises,
    yours_or_library,
)
from autoconnect_lite.paths import REPO_ROOT
from autoconnect_lite.pretrain.sample import nucleus_mask
from autoconnect_lite.skeleton import quantize

NOTEBOOKS = sorted((REPO_ROOT / "notebooks").glob("[0-9][0-9]_*.ipynb"))
SOLUTIONS = REPO_ROOT / "notebooks" / "solutions"
EXERCISES = all_exercises()


def exercise_cells(notebook: Path) -> list[tuple[str, str, str]]:
    """(function name, stub source, source of the next code cell) of every cell tagged
    ``exercise``."""
    cells = json.loads(notebook.read_text(encoding="utf-8"))["cells"]
    code = [c for c in cells if c["cell_type"] == "code"]
    out = []
    for i, cell in enumerate(code):
        if "exercise" not in cell["metadata"].get("tags", []):
            continue
        source = "".join(cell["source"])
        names = [n.name for n in ast.parse(source).body if isinstance(n, ast.FunctionDef)]
        assert len(names) == 1, f"{notebook.name}: an exercise cell defines one function: {names}"
        after = "".join(code[i + 1]["source"]) if i + 1 < len(code) else ""
        out.append((names[0], source, after))
    return out


def notebook_names(notebook: Path) -> set[str]:
    """Every name a notebook's code cells bind: imports, assignments, definitions."""
    names: set[str] = set()
    for cell in json.loads(notebook.read_text(encoding="utf-8"))["cells"]:
        if cell["cell_type"] != "code":
            continue
        source = "".join(l for l in cell["source"] if not l.lstrip().startswith(("%", "!")))
        for node in ast.walk(ast.parse(source)):
            if isinstance(node, (ast.Import, ast.ImportFrom)):
                names |= {(a.asname or a.name).split(".")[0] for a in node.names}
            elif isinstance(node, (ast.FunctionDef, ast.ClassDef)):
                names.add(node.name)
            elif isinstance(node, ast.Name) and isinstance(node.ctx, ast.Store):
                names.add(node.id)
    return names


def global_names(function) -> set[str]:
    """The module-level names ``function`` (and the functions inside it) refers to."""
    names, codes = set(), [function.__code__]
    while codes:
        code = codes.pop()
        names |= set(code.co_names)
        codes += [c for c in code.co_consts if hasattr(c, "co_names")]
    return names & set(function.__globals__)


CELLS = {nb.name: exercise_cells(nb) for nb in NOTEBOOKS}
STUBS = [(nb, name, source, after) for nb, cells in CELLS.items() for name, source, after in cells]


def solution(name: str):
    """The function ``name`` of the lesson's solutions file."""
    lesson = EXERCISES[name].lesson
    (path,) = SOLUTIONS.glob(f"{lesson}_*.py")
    spec = importlib.util.spec_from_file_location(f"solutions_{lesson}", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return getattr(module, name)


def test_every_lesson_has_at_least_two_exercises_and_each_is_checked():
    assert len(NOTEBOOKS) == 8
    for notebook, cells in CELLS.items():
        assert len(cells) >= 2, f"{notebook} has {len(cells)} exercises"
        for name, _, _ in cells:
            assert EXERCISES[name].lesson == notebook[:2], (notebook, name)
    assert sorted(name for _, name, _, _ in STUBS) == sorted(EXERCISES)


@pytest.mark.parametrize("notebook, name, source, after", STUBS, ids=[s[1] for s in STUBS])
def test_the_stub_is_not_attempted_and_the_next_cell_checks_it(notebook, name, source, after):
    check = EXERCISES[name].check
    assert f"{check.__name__}({name})" in after, f"{notebook}: the cell after {name} checks it"
    assert f"from autoconnect_lite.exercises.{check.__module__.rsplit('.', 1)[1]} import" in after
    namespace: dict = {}
    exec(compile(source, f"{notebook}:{name}", "exec"), namespace)  # noqa: S102 (the stub)
    result = check(namespace[name])
    assert result.status == NOT_ATTEMPTED, result
    assert "not attempted yet" in repr(result)
    assert 5 <= len(source.splitlines()) <= 30, "a small stub"


@pytest.mark.parametrize("name", sorted(EXERCISES))
def test_the_solution_passes(name):
    result = EXERCISES[name].check(solution(name))
    assert result.status == CORRECT, result
    assert result.passed and repr(result).startswith(f"Exercise {EXERCISES[name].lesson}.")


@pytest.mark.parametrize("name", sorted(EXERCISES))
def test_a_revealed_solution_runs_in_its_notebook(name):
    # `%load -s name solutions/NN_x.py` pastes the function alone: what it uses at module
    # level must be a name the notebook has
    (notebook,) = [nb for nb in NOTEBOOKS if nb.name.startswith(EXERCISES[name].lesson)]
    missing = global_names(solution(name)) - notebook_names(notebook)
    assert not missing, f"{name} uses {missing}, which {notebook.name} does not define"


# ---------------------------------------------------------------------- wrong answers
# Typical mistakes, at least one per exercise. Each must be reported as wrong, naming the
# case and what was expected.


def levels_in_index_order(parents):
    levels = np.zeros(len(parents), dtype=int)
    for j, p in enumerate(parents):  # a parent numbered after its child is still 0 here
        levels[j] = 0 if p < 0 else levels[p] + 1
    return levels


def world_transforms(skeleton, rotations):  # G_j, forgetting M_j = G_j T(-p_j)
    m = solution("my_skinning_matrices")(skeleton, rotations)
    to_joint = np.tile(np.eye(4), (skeleton.n_joints, 1, 1))
    to_joint[:, :3, 3] = skeleton.joints
    return m @ to_joint


def encode_with_e1_everywhere(skeleton, tok):  # the deepest level's joints keep their E1
    q = quantize(skeleton.joints)
    out, level = [tok.BOS, *q[skeleton.root], tok.E2], [skeleton.root]
    while level:
        below = [c for j in level for c in skeleton.children[j]]
        for j in level:
            for c in skeleton.children[j]:
                out.extend(q[c])
            out.append(tok.E1)
        out.append(tok.E2)
        level = below
    return [int(t) for t in out] + [tok.EOS]


def encode_children_by_index(skeleton, tok):  # siblings in index order, not canonical
    q = quantize(skeleton.joints)
    out, level = [tok.BOS, *q[skeleton.root], tok.E2], [skeleton.root]
    children = [sorted(c) for c in skeleton.children]
    while any(children[j] for j in level):
        below = []
        for j in level:
            for c in children[j]:
                out.extend(q[c])
                below.append(c)
            out.append(tok.E1)
        out.append(tok.E2)
        level = below
    return [int(t) for t in out] + [tok.EOS]


def parents_without_e1(tokens, tok):  # every joint of a level hangs from its first parent
    parents, coords, previous, current = [-1], 0, [0], []
    for t in tokens[5:]:
        if t < tok.n_bins:
            coords += 1
            if coords % 3 == 0:
                current.append(len(parents))
                parents.append(previous[0])
        elif t == tok.E2:
            previous, current = current, []
    return parents


def level_ids_eos_not_lowered(tokens, tok):
    out, seen = [], 0
    for t in tokens:
        out.append(seen)
        seen += t == tok.E2
    return out


def sampling_step_without_the_mask(logits, allowed, temperature, top_p):
    return solution("my_sampling_step")(logits, torch.ones_like(allowed), temperature, top_p)


def sampling_step_not_renormalized(logits, allowed, temperature, top_p):  # the nucleus alone
    probs = torch.softmax(logits.masked_fill(~allowed, float("-inf")) / max(temperature, 1e-9), 1)
    return probs.masked_fill(~nucleus_mask(probs, top_p), 0.0)


def nucleus_cumsum_within(probs, top_p):  # stops one token early: the mass may not reach top_p
    order = np.argsort(-probs)
    keep = np.cumsum(probs[order]) <= top_p
    out = np.zeros_like(probs)
    out[order[keep]] = probs[order[keep]]
    return out / max(out.sum(), 1e-300)


def nucleus_not_renormalized(probs, top_p):
    kept = solution("my_nucleus")(probs, top_p) > 0
    return np.where(kept, probs, 0.0)


def loss_with_the_wrong_mask(logits, tokens, mask):  # counts the first PAD as a target
    m = mask[:, :-1]
    return F.cross_entropy(logits[:, :-1][m], tokens[:, 1:][m])


def cd_j2b_own_bones(pred, gt):
    def one_way(a, b):
        return np.linalg.norm(a[:, None] - b[None], axis=2).min(axis=1).mean()

    return 0.5 * (
        one_way(pred.joints, metrics.bone_samples(pred))
        + one_way(gt.joints, metrics.bone_samples(gt))
    )


def reward_without_the_clamp(pred, gt):
    if pred is None:
        return 0.0
    r_cd = sum(
        1 - cd / 0.10
        for cd in (metrics.cd_j2j(pred, gt), metrics.cd_j2b(pred, gt), metrics.cd_b2b(pred, gt))
    )
    r_ted = 1 - metrics.tree_edit_distance(pred, gt) / (pred.n_joints + gt.n_joints)
    return r_cd + r_ted + metrics.hierarchical_jaccard(pred, gt)


def pairs_with_a_strict_margin(rewards, threshold=3.0, margin=0.5):
    return [
        (i, j) if rewards[i] > rewards[j] else (j, i)
        for i in range(len(rewards))
        for j in range(i + 1, len(rewards))
        if max(rewards[i], rewards[j]) >= threshold and abs(rewards[i] - rewards[j]) >= margin
    ]


def dpo_loss_naive_sigmoid(pol_good, pol_bad, ref_good, ref_bad, r_good, r_bad, beta=0.3):
    margin = (pol_good - ref_good) - (pol_bad - ref_bad)  # log(sigmoid) is -inf at -3000
    return (-torch.log(torch.sigmoid(beta * margin)) * (r_good - r_bad)).mean()


def plain_dpo_loss(pol_good, pol_bad, ref_good, ref_bad, r_good, r_bad, beta=0.3):
    margin = (pol_good - ref_good) - (pol_bad - ref_bad)
    return -F.logsigmoid(beta * margin).mean()


def dpo_loss_in_numpy(pol_good, pol_bad, ref_good, ref_bad, r_good, r_bad, beta=0.3):
    # the right value, but a float: no gradient reaches the policy
    margin = ((pol_good - ref_good) - (pol_bad - ref_bad)).detach().numpy()
    return float(np.mean(np.logaddexp(0.0, -beta * margin) * (r_good - r_bad).numpy()))


def dpo_loss_detached(pol_good, pol_bad, ref_good, ref_bad, r_good, r_bad, beta=0.3):
    # the right value, but the preferred side's log-probability is cut off from the gradient
    return solution("my_dpo_loss")(
        pol_good.detach(), pol_bad, ref_good, ref_bad, r_good, r_bad, beta
    )


def gradient_without_beta(margin, gap, beta=0.3):
    return -gap / (1 + np.exp(beta * margin))


def distance_to_the_line(x, a, b):  # no clamp of t to [0, 1]
    ab = b - a
    t = (x - a) @ ab / max(ab @ ab, 1e-12)
    return np.linalg.norm(x - (a + t[:, None] * ab), axis=1)


def the_least_probable_joints(prob, k):
    return solution("my_select_joints")(-prob, k)


def the_right_joints_least_probable_first(prob, k):
    return solution("my_select_joints")(prob, k)[:, ::-1]


def precision_and_recall_swapped(pred, gt):
    precision, recall, l1 = solution("my_influence_scores")(pred, gt)
    return recall, precision, l1


def solid_distances_six_neighbours(solid, pitch, start):  # faces only: no diagonal steps
    from scipy import sparse
    from scipy.sparse import csgraph

    cells = np.argwhere(solid)
    number = np.full(solid.shape, -1)
    number[tuple(cells.T)] = np.arange(len(cells))
    rows, cols = [], []
    for step in np.vstack([np.eye(3, dtype=int), -np.eye(3, dtype=int)]):
        other = cells + step
        inside = ((other >= 0) & (other < solid.shape)).all(axis=1)
        neighbour = np.full(len(cells), -1)
        neighbour[inside] = number[tuple(other[inside].T)]
        rows.append(np.flatnonzero(neighbour >= 0))
        cols.append(neighbour[neighbour >= 0])
    n, k = len(cells), len(start)
    field, cell = np.nonzero(np.isfinite(start))
    lengths = [np.full(sum(len(r) for r in rows), pitch), np.maximum(start[field, cell], 1e-12)]
    graph = sparse.csr_matrix(
        (
            np.concatenate(lengths),
            (np.concatenate([*rows, n + field]), np.concatenate([*cols, cell])),
        ),
        shape=(n + k, n + k),
    )
    return csgraph.dijkstra(graph, indices=np.arange(n, n + k))[:, :n]


def solid_distances_in_straight_lines(solid, pitch, start):  # through the walls
    cells = np.argwhere(solid) * pitch
    gap = np.linalg.norm(cells[:, None] - cells[None], axis=2)  # (N, N)
    return (start[:, :, None] + gap[None]).min(axis=1)


def solid_distances_in_voxel_steps(solid, pitch, start):  # forgets the pitch
    return solution("my_solid_distances")(solid, 1.0, start)


def scaled_the_wrong_way(points, vertices):
    lo, hi = vertices.min(axis=0), vertices.max(axis=0)
    return points * (hi - lo).max() ** -1 + (lo + hi) / 2


def centred_on_the_mean(points, vertices):
    return points * (vertices.max(axis=0) - vertices.min(axis=0)).max() + vertices.mean(axis=0)


def lbs_without_translation(x, w, matrices):
    return np.einsum("j,jab->ab", w, matrices)[:3, :3] @ x


def decoder_input_without_levels(
    token_table, position_table, level_table, tokens, level_ids, start=0
):
    return solution("my_decoder_input")(token_table, position_table, None, tokens, level_ids, start)


def decoder_input_from_position_zero(
    token_table, position_table, level_table, tokens, level_ids, start=0
):
    return solution("my_decoder_input")(token_table, position_table, level_table, tokens, level_ids)


def decoder_input_levels_wrapped(
    token_table, position_table, level_table, tokens, level_ids, start=0
):
    x = token_table[tokens] + position_table[start : start + tokens.shape[1]]
    if level_table is not None:  # a level beyond the table wraps round instead of clamping
        x = x + level_table[level_ids % len(level_table)]
    return x


def unpaired_bootstrap(a, b, n=10000, seed=0, confidence=0.95):
    keep = ~(np.isnan(a) | np.isnan(b))
    a, b = a[keep], b[keep]
    rng = np.random.default_rng(seed)
    means = b[rng.integers(0, len(b), (n, len(b)))].mean(axis=1) - a[
        rng.integers(0, len(a), (n, len(a)))
    ].mean(axis=1)
    alpha = (1 - confidence) / 2
    lo, hi = np.quantile(means, [alpha, 1 - alpha])
    return (b - a).mean(), lo, hi


def verdict_ignoring_direction(key, mean_diff, lo, hi):
    if lo <= 0 <= hi:
        return "no clear change"
    return "better" if mean_diff > 0 else "worse"


WRONG_ANSWERS = {
    "my_levels": [levels_in_index_order],
    "my_skinning_matrices": [world_transforms],
    "my_encode": [encode_with_e1_everywhere, encode_children_by_index],
    "my_decode_parents": [parents_without_e1],
    "my_level_ids": [level_ids_eos_not_lowered],
    "my_sampling_step": [sampling_step_without_the_mask, sampling_step_not_renormalized],
    "my_nucleus": [nucleus_cumsum_within, nucleus_not_renormalized],
    "my_next_token_loss": [loss_with_the_wrong_mask],
    "my_cd_j2b": [cd_j2b_own_bones],
    "my_reward": [reward_without_the_clamp],
    "my_preference_pairs": [pairs_with_a_strict_margin],
    "my_dpo_loss": [dpo_loss_naive_sigmoid, plain_dpo_loss, dpo_loss_in_numpy, dpo_loss_detached],
    "my_margin_gradient": [gradient_without_beta],
    "my_segment_distance": [distance_to_the_line],
    "my_select_joints": [the_least_probable_joints, the_right_joints_least_probable_first],
    "my_influence_scores": [precision_and_recall_swapped],
    "my_solid_distances": [
        solid_distances_six_neighbours,
        solid_distances_in_straight_lines,
        solid_distances_in_voxel_steps,
    ],
    "my_to_input_frame": [scaled_the_wrong_way, centred_on_the_mean],
    "my_lbs_vertex": [lbs_without_translation],
    "my_decoder_input": [
        decoder_input_without_levels,
        decoder_input_from_position_zero,
        decoder_input_levels_wrapped,
    ],
    "my_paired_bootstrap": [unpaired_bootstrap],
    "my_verdict": [verdict_ignoring_direction],
}
WRONG_CASES = [(name, f) for name, fs in WRONG_ANSWERS.items() for f in fs]


def test_every_exercise_has_a_wrong_answer():
    assert set(WRONG_ANSWERS) == set(EXERCISES)


@pytest.mark.parametrize("name, answer", WRONG_CASES, ids=[f.__name__ for _, f in WRONG_CASES])
def test_a_wrong_answer_fails_and_says_what_was_expected(name, answer):
    result = EXERCISES[name].check(answer)
    assert result.status == WRONG, result
    assert "not quite" in repr(result) and "case " in result.message
    assert "expected" in result.message, result
    assert result.inputs is not None  # the failing case's arguments, to retry by hand
    got = answer(*result.inputs)
    assert got is not None


def test_an_answer_that_raises_is_wrong_not_an_error():
    def broken(parents):
        return parents[len(parents) + 5]

    result = EXERCISES["my_levels"].check(broken)
    assert result.status == WRONG and "raised IndexError" in result.message


def test_a_stub_that_returns_none_is_not_attempted():
    def my_reward(pred, gt):
        """Write the body."""

    assert EXERCISES["my_reward"].check(my_reward).status == NOT_ATTEMPTED


# ---------------------------------------------------------------------- the spine
# A lesson's central exercise is used by its later cells: the student's function once
# attempted (right or wrong), the library's while it is the stub.


def stub(*args):
    raise NotImplementedError("the stub as shipped")


def test_the_library_runs_while_the_exercise_is_the_stub_and_yours_once_written():
    from autoconnect_lite.exercises.tokenization import check_encode, library_encode

    chosen = yours_or_library(check_encode(stub), stub, library_encode)
    assert chosen.function is library_encode and not chosen.yours
    assert "not attempted yet" in repr(chosen) and "the library's library_encode" in repr(chosen)
    right = solution("my_encode")
    chosen = yours_or_library(check_encode(right), right, library_encode)
    assert chosen.function is right and chosen.yours and "run your my_encode." in repr(chosen)
    wrong = encode_with_e1_everywhere
    chosen = yours_or_library(check_encode(wrong), wrong, library_encode)
    assert chosen.function is wrong and "found wrong" in repr(chosen)


def test_lesson_00s_character_is_posed_with_the_chosen_matrices():
    from conftest import make_tube_character

    from autoconnect_lite import lbs, viz
    from autoconnect_lite.exercises.tour import check_skinning_matrices

    ch = make_tube_character(n_joints=5)
    sk, w = ch.skeleton, ch.weights
    frames = lbs.swing_animation(sk, amplitude_deg=40, n_frames=4, seed=1)
    default = [lbs.linear_blend_skinning(ch.vertices, sk, w, f) for f in frames]
    fallback = yours_or_library(check_skinning_matrices(stub), stub, lbs.skinning_matrices)
    assert not fallback.yours
    player = viz.pose_player(ch, frames, matrices=fallback)
    try:  # the lesson's player poses every frame (and its strip) with the function chosen
        for t, expected in enumerate(default):
            vertices, joints = player.frame(t)
            np.testing.assert_array_equal(vertices, expected)
            np.testing.assert_array_equal(joints, lbs.posed_joints(sk, frames[t]))
    finally:
        player.view.close()
    right = solution("my_skinning_matrices")
    np.testing.assert_allclose(
        lbs.linear_blend_skinning(ch.vertices, sk, w, frames[1], matrices=right), default[1]
    )
    chosen = yours_or_library(
        check_skinning_matrices(world_transforms), world_transforms, lbs.skinning_matrices
    )
    assert chosen.yours and not chosen.result.passed
    rest = lbs.linear_blend_skinning(ch.vertices, sk, w, np.tile(np.eye(3), (5, 1, 1)), chosen)
    assert not np.allclose(rest, ch.vertices)  # the lesson's rest-pose assertion fails
    player = viz.pose_player(ch, frames, matrices=chosen)
    try:
        assert not np.allclose(player.frame(1)[0], default[1])
        assert not np.allclose(player.frame(1)[1], lbs.posed_joints(sk, frames[1]))
    finally:
        player.view.close()

    def too_few(skeleton, rotations):
        return lbs.skinning_matrices(skeleton, rotations)[:-1]

    with pytest.raises(ValueError, match=r"too_few returned shape \(4, 4, 4\), expected"):
        lbs.linear_blend_skinning(ch.vertices, sk, w, frames[0], matrices=too_few)


def test_lesson_01s_length_table_is_written_by_the_chosen_encoder():
    from autoconnect_lite.exercises.tokenization import check_encode, library_encode
    from autoconnect_lite.tokenizer.baselines import sequence_lengths
    from autoconnect_lite.zoo import make_character

    zoo = [make_character(family, 0).skeleton for family in ("biped", "spider", "bird")]
    default = sequence_lengths(zoo)
    fallback = yours_or_library(check_encode(stub), stub, library_encode)
    np.testing.assert_array_equal(
        sequence_lengths(zoo, encode=fallback)["Auto-Connect"], default["Auto-Connect"]
    )
    wrong = yours_or_library(
        check_encode(encode_with_e1_everywhere), encode_with_e1_everywhere, library_encode
    )
    lengths = sequence_lengths(zoo, encode=wrong)
    assert (lengths["Auto-Connect"] > default["Auto-Connect"]).all()  # one E1 more per leaf
    np.testing.assert_array_equal(lengths["Magic-hier"], default["Magic-hier"])


def test_lesson_02s_sampler_runs_the_chosen_step():
    from autoconnect_lite.exercises.rigformer import check_sampling_step
    from autoconnect_lite.model import RigFormer, RigFormerConfig
    from autoconnect_lite.pretrain.sample import (
        SamplingOptions,
        generate,
        next_token_distribution,
        predict_skeletons,
    )

    torch.manual_seed(0)
    model = RigFormer(RigFormerConfig.preset("tiny", max_len=120)).eval()
    points = np.random.default_rng(0).normal(size=(model.config.n_points, 6)).astype(np.float32)
    options = SamplingOptions(temperature=1.0, top_p=0.9)
    default = generate(model, points, 3, options, seed=1)
    fallback = yours_or_library(check_sampling_step(stub), stub, next_token_distribution)
    assert generate(model, points, 3, options, seed=1, step=fallback) == default
    right = solution("my_sampling_step")
    assert generate(model, points, 3, options, seed=1, step=right) == default

    def least_likely(logits, allowed, temperature, top_p):  # a different step: the worst token
        return solution("my_sampling_step")(-logits, allowed, 0.0, 1.0)

    chosen = yours_or_library(
        check_sampling_step(least_likely), least_likely, next_token_distribution
    )
    assert chosen.yours and not chosen.result.passed
    other = predict_skeletons(model, points, 3, options, seed=1, step=chosen)
    assert [p.tokens for p in other] != default
    # the grammar mask is the step's to apply; this step keeps it, so each is still a tree
    assert all(p.valid for p in other)


def test_lesson_03s_ranking_uses_the_chosen_reward():
    from autoconnect_lite.exercises.reward_design import check_reward, library_reward
    from autoconnect_lite.reward import rank_candidates
    from autoconnect_lite.scoring.perturb import Perturbation
    from autoconnect_lite.zoo import make_character

    gt = make_character("biped", 7).skeleton
    candidates = [Perturbation(jitter=s, seed=k).apply(gt) for k, s in enumerate((0.03, 0.0, 0.01))]
    order, totals = rank_candidates(candidates, gt)
    assert order.tolist() == [1, 2, 0] and totals[1] == 5.0
    fallback = yours_or_library(check_reward(stub), stub, library_reward)
    same_order, same = rank_candidates(candidates, gt, fallback)
    np.testing.assert_array_equal(same_order, order)
    np.testing.assert_allclose(same, totals)

    def jitter_loving(pred, gt):  # a different reward: the further, the better
        return metrics.cd_j2j(pred, gt)

    chosen = yours_or_library(check_reward(jitter_loving), jitter_loving, library_reward)
    assert rank_candidates(candidates, gt, chosen)[0].tolist() == [0, 2, 1]


def test_lesson_04s_live_post_training_trains_with_the_chosen_loss(cache, tmp_path):
    from conftest import handmade_preference_set

    from autoconnect_lite.dpo import reward_weighted_dpo_loss
    from autoconnect_lite.dpo.post_train import DPOConfig, post_train
    from autoconnect_lite.exercises.dpo import check_dpo_loss
    from autoconnect_lite.model import RigFormer, RigFormerConfig, load_checkpoint, save_checkpoint

    torch.manual_seed(0)
    torch.set_num_threads(1)
    init = save_checkpoint(RigFormer(RigFormerConfig.preset("tiny")), tmp_path / "tiny")
    prefs = handmade_preference_set(load_checkpoint(init))
    config = DPOConfig(sft_weight=0.0, lr=3e-3, warmup_steps=1, steps=3, pairs_per_step=2)

    def dpo_column(name, term=None):
        out = tmp_path / name
        summary = post_train(
            init,
            prefs,
            config,
            out,
            log_every=1,
            val_every=0,
            val_count=1,
            progress=False,
            dpo_term=term,
        )
        assert summary["dpo_term_given"] == (term is not None)
        rows = [json.loads(line) for line in (out / "train_log.jsonl").read_text().splitlines()]
        return [r["dpo"] for r in rows if r["kind"] == "train"]

    default = dpo_column("default")
    fallback = yours_or_library(check_dpo_loss(stub), stub, reward_weighted_dpo_loss)
    assert not fallback.yours and dpo_column("fallback", fallback) == default
    right = solution("my_dpo_loss")
    np.testing.assert_allclose(dpo_column("right", right), default, rtol=1e-5)
    chosen = yours_or_library(
        check_dpo_loss(plain_dpo_loss), plain_dpo_loss, reward_weighted_dpo_loss
    )
    assert chosen.yours and not chosen.result.passed
    plain = dpo_column("plain", chosen)  # no reward gap: other values from the first step on
    assert not np.allclose(plain, default, rtol=1e-3)
    with pytest.raises(ValueError, match="sft"):
        post_train(init, prefs, DPOConfig(loss="sft"), tmp_path / "sft", dpo_term=right)
    with pytest.raises(ValueError, match="expected a scalar tensor"):
        post_train(
            init,
            prefs,
            config,
            tmp_path / "numpy",
            val_every=0,
            val_count=1,
            progress=False,
            dpo_term=dpo_loss_in_numpy,
        )


def test_lesson_05s_weights_are_predicted_over_the_chosen_selection():
    from conftest import make_tube_character

    from autoconnect_lite.exercises.skinning import check_select_joints
    from autoconnect_lite.skinning import (
        SkinningConfig,
        SkinningModel,
        compute_features,
        top_k_joints,
    )

    character = make_tube_character(n_joints=5)
    features = compute_features(character)
    torch.manual_seed(0)
    model = SkinningModel(SkinningConfig(selection="geodesic", k=3))
    own_w, own_sel = model.predict(features)
    with torch.no_grad():
        prob = torch.sigmoid(model.influence_logits(features)).numpy()
    fallback = yours_or_library(check_select_joints(stub), stub, top_k_joints)
    w, sel = model.predict(features, selected=fallback(prob, 3))
    np.testing.assert_array_equal(sel, own_sel)
    np.testing.assert_allclose(w, own_w, atol=1e-6)
    chosen = yours_or_library(
        check_select_joints(the_least_probable_joints), the_least_probable_joints, top_k_joints
    )
    w_other, sel_other = model.predict(features, selected=chosen(prob, 3))
    assert not np.array_equal(sel_other, own_sel) and not np.allclose(w_other, own_w)


def test_lesson_06s_creature_is_skinned_with_the_chosen_paths():
    from conftest import make_tube_character

    from autoconnect_lite.exercises.end_to_end import check_solid_distances
    from autoconnect_lite.skinning import SkinningConfig, SkinningModel, predict_weights
    from autoconnect_lite.skinning.geodesic import solid_distances

    character = make_tube_character(n_joints=5)
    torch.manual_seed(0)
    model = SkinningModel(SkinningConfig(selection="geodesic", k=3, resolution=24))
    default = predict_weights(model, character.mesh, character.skeleton)
    fallback = yours_or_library(check_solid_distances(stub), stub, solid_distances)
    assert not fallback.yours
    np.testing.assert_array_equal(
        predict_weights(model, character.mesh, character.skeleton, fallback), default
    )
    right = solution("my_solid_distances")
    np.testing.assert_allclose(
        predict_weights(model, character.mesh, character.skeleton, right), default, atol=1e-6
    )

    def far_inside(solid, pitch, start):  # a different geodesic: every path ten times longer
        return 10 * solid_distances(solid, pitch, start)

    chosen = yours_or_library(check_solid_distances(far_inside), far_inside, solid_distances)
    assert chosen.yours and not chosen.result.passed
    other = predict_weights(model, character.mesh, character.skeleton, chosen)
    assert not np.allclose(other, default, atol=1e-3)

    def wrong_shape(solid, pitch, start):
        return solid_distances(solid, pitch, start)[:, :-1]

    with pytest.raises(ValueError, match="wrong_shape returned shape"):
        predict_weights(model, character.mesh, character.skeleton, wrong_shape)


def test_lesson_07s_table_1_is_decoded_with_the_chosen_decoder_input(tmp_path):
    from autoconnect_lite.exercises.statistics import check_decoder_input
    from autoconnect_lite.model import RigFormer, RigFormerConfig, decoder_input, save_checkpoint
    from autoconnect_lite.paper.tables import evaluate_rig_checkpoints
    from autoconnect_lite.pretrain.sample import generate

    torch.manual_seed(0)
    model = RigFormer(RigFormerConfig.preset("tiny", max_len=120)).eval()
    points = np.random.default_rng(0).normal(size=(model.config.n_points, 6)).astype(np.float32)
    default = generate(model, points, 2, seed=1)
    fallback = yours_or_library(check_decoder_input(stub), stub, decoder_input)
    model.decoder_input = fallback
    assert not fallback.yours and generate(model, points, 2, seed=1) == default
    model.decoder_input = solution("my_decoder_input")
    assert generate(model, points, 2, seed=1) == default

    def loud_levels(token_table, position_table, level_table, tokens, level_ids, start=0):
        # a different input: the level term a hundred times as strong
        x = decoder_input(token_table, position_table, None, tokens, level_ids, start)
        return x + 100 * level_table[level_ids.clamp(max=len(level_table) - 1)]

    chosen = yours_or_library(check_decoder_input(loud_levels), loud_levels, decoder_input)
    assert chosen.yours and not chosen.result.passed
    model.decoder_input = chosen
    assert generate(model, points, 2, seed=1) != default

    model.decoder_input = lambda *args: decoder_input(*args)[:, :-1]
    with pytest.raises(ValueError, match="expected a tensor of shape"):
        generate(model, points, 1)

    # evaluate_rig_checkpoints runs every model it loads with the given input
    model.decoder_input = decoder_input
    directory = save_checkpoint(model, tmp_path / "tiny")
    calls = []

    def counted(*args):
        calls.append(args[3].shape)
        return decoder_input(*args)

    plain = evaluate_rig_checkpoints({"tiny": directory}, 1)["tiny"]
    spied = evaluate_rig_checkpoints({"tiny": directory}, 1, decoder_input=counted)["tiny"]
    assert calls and [p.tokens for p in spied.predictions] == [p.tokens for p in plain.predictions]
    louder = evaluate_rig_checkpoints({"tiny": directory}, 1, decoder_input=chosen)["tiny"]
    assert [p.tokens for p in louder.predictions] != [p.tokens for p in plain.predictions]
