"""The claims scoreboard and the checkpoint catalogue: every figure on them is the one in
the shipped files, a missing file stops them with its name, and a lesson's row carries its
live figure."""

from __future__ import annotations

import json
import shutil

import numpy as np
import pytest

from autoconnect_lite.paper import catalogue, scoreboard, shipped
from autoconnect_lite.paper.tables import PAPER_TABLES, PairedChange
from autoconnect_lite.paths import CHECKPOINTS, REPO_ROOT

NOTEBOOKS = REPO_ROOT / "notebooks"

#: Each claim's shipped file, its baseline and method as the file names them, and the
#: metric the row compares.
SOURCES = {
    "tokens": ("rigformer_magic_hier/ablation.json", "rigformer_magic_hier", "rigformer_shape"),
    "tokenization": (
        "rigformer_magic_hier/ablation.json",
        "rigformer_magic_hier",
        "rigformer_shape",
    ),
    "dpo": ("rigformer_dpo/ablation.json", "rigformer", "rigformer_dpo"),
    "skinning": ("skinning/mix_compare_rest.json", "mix_knn", "mix_geodesic"),
}


def stored(source: str) -> dict:
    return json.loads((CHECKPOINTS / source).read_text())


def test_the_board_has_the_four_claims_in_lesson_order():
    assert [c.key for c in scoreboard.CLAIMS] == list(SOURCES)
    lessons = [next(iter(c.lessons)) for c in scoreboard.CLAIMS]
    assert lessons == sorted(lessons)
    for c in scoreboard.CLAIMS:  # each compares a metric the paper's own table reports
        table, method, baseline = c.paper
        assert c.metric in PAPER_TABLES[table].rows[method]
        assert c.metric in PAPER_TABLES[table].rows[baseline]


@pytest.mark.parametrize("key", list(SOURCES))
def test_each_shipped_figure_is_the_one_in_its_file(key):
    source, base, method = SOURCES[key]
    raw = stored(source)
    (claim,) = scoreboard.claim(key)
    fig = claim.shipped()
    assert fig.source == source
    assert fig.count == raw["characters"]["count"]
    assert fig.before == raw["summaries"][base][claim.metric]
    assert fig.after == raw["summaries"][method][claim.metric]
    if key == "tokens":  # counts: no interval stored, the change is the difference
        assert not fig.has_interval and fig.change == fig.after - fig.before
    else:
        c = raw["changes"][method][claim.metric]
        assert (fig.change, fig.lo, fig.hi) == (c["mean_change"], c["low"], c["high"])


def test_the_paper_figure_is_its_table_and_the_board_prints_both():
    board = scoreboard.board()
    for c in scoreboard.CLAIMS:
        table, method, baseline = c.paper
        rows = PAPER_TABLES[table].rows
        assert board.paper[c.key].change == pytest.approx(
            rows[method][c.metric] - rows[baseline][c.metric]
        )
    text = board.markdown()
    assert text == board._repr_markdown_()
    lines = text.splitlines()
    assert len(lines) == 2 + len(scoreboard.CLAIMS)
    dpo = next(line for line in lines if "DPO" in line)
    c = stored("rigformer_dpo/ablation.json")["changes"]["rigformer_dpo"]["cd_j2j"]
    assert f"[{100 * c['low']:+.2f}, {100 * c['high']:+.2f}]" in dpo
    assert dpo.count("not measured here") == 1  # no live figure given


def test_a_verdict_follows_the_interval_and_the_metric_direction():
    (dpo,) = scoreboard.claim("dpo")  # cd_j2j: lower is better
    fig = scoreboard.Figure(0.05, 0.04, -0.01, -0.02, -0.005, 10, "x")
    assert scoreboard.verdict(dpo, fig) == "as the paper"
    assert scoreboard.verdict(dpo, fig.__class__(0, 0, 0.01, 0.005, 0.02, 10, "x")) == (
        "the opposite"
    )
    assert scoreboard.verdict(dpo, fig.__class__(0, 0, -0.01, -0.02, 0.01, 10, "x")) == (
        "no clear change"
    )
    expected = {
        c.key: scoreboard.verdict(c, scoreboard.board().shipped[c.key]) for c in scoreboard.CLAIMS
    }
    assert scoreboard.board().verdicts() == expected


def test_a_lesson_row_carries_its_live_figure():
    change = PairedChange("knn", "geodesic", "avg_l1", -0.02, -0.03, -0.01, 12)
    board = scoreboard.row("05_geodesic_skinning", live=change)
    assert [c.key for c in board.claims] == ["skinning"]
    (line,) = board.markdown().splitlines()[2:]
    assert "-0.0200 [-0.0300, -0.0100] (live, 12 characters; as the paper)" in line
    assert scoreboard.row("05", live=-0.5).live["skinning"]["05"].change == -0.5
    assert [c.key for c in scoreboard.row("03").claims] == ["dpo"]  # the reward feeds DPO
    with pytest.raises(KeyError, match="no claim '06'"):
        scoreboard.row("06")
    with pytest.raises(ValueError, match="finite number"):
        scoreboard.row("05", live=float("nan"))
    with pytest.raises(KeyError, match="not on this board"):
        scoreboard.board(live={"speed": 1.0})


def test_a_live_change_is_the_paired_means_and_their_interval():
    baseline = np.array([0.05, 0.04, np.nan, 0.06, 0.03])
    method = np.array([0.04, 0.035, 0.02, 0.05, 0.025])
    fig = scoreboard.live_change(baseline, method)
    kept = ~np.isnan(baseline)  # the character without a baseline value is left out
    assert fig.count == 4 and fig.unit == "characters" and fig.source == "live"
    assert fig.before == pytest.approx(baseline[kept].mean())
    assert fig.after == pytest.approx(method[kept].mean())
    assert fig.change == pytest.approx(fig.after - fig.before)
    assert fig.lo <= fig.change <= fig.hi < 0  # every kept character improved
    (line,) = scoreboard.row("05", live=fig).markdown().splitlines()[2:]
    assert "0.0450 → 0.0375: -0.0075 [" in line and "(live, 4 characters; as the paper)" in line
    assert "geodesic-aware − k-nearest selection, both trained live" in line
    pairs = scoreboard.live_change([0.05, 0.06], [0.04, 0.07], unit="pairs")
    assert "(live, 2 pairs; no clear change)" in scoreboard.row("03", live=pairs).markdown()
    with pytest.raises(ValueError, match="one length"):
        scoreboard.live_change([0.1, 0.2], [0.1])
    with pytest.raises(ValueError, match="measured live"):
        scoreboard.row("05", live=scoreboard.claim("skinning")[0].shipped())


def test_a_claim_two_lessons_fill_carries_a_live_figure_for_each():
    (dpo,) = scoreboard.claim("dpo")
    assert list(dpo.lessons) == ["03", "04"]
    reward = scoreboard.live_change([0.05, 0.06, 0.07], [0.03, 0.04, 0.05], unit="pairs")
    board = scoreboard.board(live={"03": reward, "04_reward_guided_dpo": 0.001})
    assert set(board.live["dpo"]) == {"03", "04"}
    line = next(line for line in board.markdown().splitlines() if "DPO" in line)
    live = line.split(" | ")[4]  # the live column, one figure per lesson
    first, second = live.split("<br>")
    assert first.startswith("03, chosen − rejected") and "(live, 3 pairs; as the paper)" in first
    assert second.startswith("04, `rigformer_dpo` − its start") and "the opposite" in second
    assert "not measured here" not in live
    only = scoreboard.row("03", live=reward)
    assert set(only.live["dpo"]) == {"03"}
    with pytest.raises(
        ValueError, match="filled by lessons 03, 04: key its live figures by lesson"
    ):
        scoreboard.board(live={"dpo": -0.001})
    with pytest.raises(ValueError, match="by lesson"):
        scoreboard.row("dpo", live=-0.001)
    with pytest.raises(ValueError, match="two live figures for lesson 04"):
        scoreboard.board(live={"04": -0.001, "04_reward_guided_dpo": -0.002})
    # a claim one lesson fills may still be keyed by its name
    assert set(scoreboard.board(live={"tokens": -3.0}).live["tokens"]) == {"01"}


def test_every_lesson_on_the_board_fills_its_row_live():
    lessons = {lesson: c.key for c in scoreboard.CLAIMS for lesson in c.lessons}
    for lesson in lessons:
        (notebook,) = NOTEBOOKS.glob(f"{lesson}_*.ipynb")
        code = "\n".join(
            "".join(cell["source"])
            for cell in json.loads(notebook.read_text())["cells"]
            if cell["cell_type"] == "code"
        )
        assert f'scoreboard.row("{lesson}", live=' in code, f"{notebook.name} fills no row"


@pytest.mark.parametrize("key", ["tokens", "dpo", "skinning"])
def test_a_missing_shipped_file_is_named(key, tmp_path, monkeypatch):
    for source, _, _ in SOURCES.values():
        (tmp_path / source).parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(CHECKPOINTS / source, tmp_path / source)
    monkeypatch.setattr(shipped, "CHECKPOINTS", tmp_path)
    monkeypatch.setattr(scoreboard, "CHECKPOINTS", tmp_path)
    assert scoreboard.board().shipped["dpo"].source == "rigformer_dpo/ablation.json"
    source = SOURCES[key][0]
    (tmp_path / source).unlink()
    with pytest.raises(FileNotFoundError, match=f"{source} is missing"):
        scoreboard.board()


def test_a_file_without_the_figure_is_refused(tmp_path, monkeypatch):
    source = SOURCES["tokens"][0]
    raw = stored(source)
    del raw["summaries"]["rigformer_shape"]["mean_tokens"]
    (tmp_path / source).parent.mkdir(parents=True)
    (tmp_path / source).write_text(json.dumps(raw))
    monkeypatch.setattr(scoreboard, "CHECKPOINTS", tmp_path)
    with pytest.raises(ValueError, match=r"has no mean_tokens for rigformer_shape$"):
        scoreboard.claim("tokens")[0].shipped()


def test_the_catalogue_lists_every_shipped_checkpoint_from_its_files():
    entries = catalogue.checkpoint_catalogue()
    names = [e.name for e in entries]
    on_disk = sorted(
        p.parent.relative_to(CHECKPOINTS).as_posix() for p in CHECKPOINTS.rglob("config.json")
    )
    assert names == on_disk
    by_name = {e.name: e for e in entries}
    config = json.loads((CHECKPOINTS / "rigformer" / "config.json").read_text())
    rig = by_name["rigformer"]
    assert rig.kind == "RigFormer"
    assert (
        f"{config['meta']['step']:,} steps over {config['config']['train_count']:,}" in rig.recipe
    )
    readme = (CHECKPOINTS / "rigformer" / "README.md").read_text().splitlines()[0]
    assert rig.title == readme.removeprefix("# ")
    assert by_name["rigformer_dpo"].kind == "RigFormer + DPO"
    assert "from `rigformer`" in by_name["rigformer_dpo"].recipe
    assert by_name["skinning_knn"].recipe.startswith("knn bone selection")
    assert by_name["ablations/no_augment"].title  # the group's README heading
    encoder = json.loads((CHECKPOINTS / "shape_encoder" / "config.json").read_text())
    assert by_name["shape_encoder"].kind == "shape encoder"
    assert (
        f"{encoder['meta']['step']:,} steps over {encoder['config']['train_count']:,}"
        in by_name["shape_encoder"].recipe
    )
    assert "encoder from `shape_encoder`" in by_name["rigformer_shape"].recipe
    # runs since the first ones record their characters in the run's data record
    data = json.loads((CHECKPOINTS / "rigformer_density" / "config.json").read_text())
    data = data["meta"]["data"]
    count = data["train_count"] + data["density_count"]
    assert f"over {count:,} characters" in by_name["rigformer_density"].recipe
    table = catalogue.catalogue_markdown(entries)
    assert len(table.splitlines()) == 2 + len(entries)


def test_the_catalogue_lessons_are_the_notebooks_that_name_a_checkpoint(tmp_path):
    def lesson(name: str, *sources: str) -> None:
        cells = [{"cell_type": "code", "source": s, "metadata": {}} for s in sources]
        (tmp_path / name).write_text(json.dumps({"cells": cells}))

    lesson("01_a.ipynb", 'load("rigformer_dpo")')  # not rigformer itself
    lesson("02_b.ipynb", "CHECKPOINTS / 'rigformer' / 'x.json'", "`no_augment` and `baseline`")
    lesson("03_c.ipynb", "the `ablations/baseline` run, the skinning lesson")
    lessons = {e.name: e.lessons for e in catalogue.checkpoint_catalogue(tmp_path)}
    assert lessons["rigformer"] == ("02",)
    assert lessons["rigformer_dpo"] == ("01",)
    assert lessons["ablations/no_augment"] == ("02",)
    assert lessons["ablations/baseline"] == ("03",)  # a generic leaf counts only in full
    assert lessons["skinning"] == ()  # the word in prose is not the checkpoint
    assert all(e.lessons == () for e in catalogue.checkpoint_catalogue(tmp_path / "none"))
