"""The evaluation report: rows, means, table, flat JSON, rig rows, paired bootstrap."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from autoconnect_lite import Skeleton
from autoconnect_lite.scoring.registry import RIG_KEYS
from autoconnect_lite.scoring.reports import (
    PairedChange,
    Report,
    paired_bootstrap,
    paired_change,
    paired_relative_change,
    rig_report,
    skeleton_report_row,
)


def chain(n, dz=0.05, x=0.0):
    return Skeleton([[x, 0, i * dz] for i in range(n)], [-1] + list(range(n - 1)))


def test_means_skip_undefined_values():
    rep = Report("t")
    rep.add("a", {"cd_j2j": 0.02, "total": 4.0, "valid": 1})
    rep.add("b", {"cd_j2j": math.nan, "total": 0.0, "valid": 0})
    rep.add("c", {"cd_j2j": 0.04, "total": 5.0, "valid": 1})
    means = rep.means()
    assert means["cd_j2j"] == pytest.approx(0.03) and means["total"] == pytest.approx(3.0)
    assert rep.keys == ["cd_j2j", "total", "valid"] and rep.ids == ["a", "b", "c"]
    summary = rep.summary({"seconds_per_character": 0.5})
    assert summary["valid_rate"] == pytest.approx(2 / 3) and "valid" not in summary
    assert summary["count"] == 3 and summary["seconds_per_character"] == 0.5


def test_rows_are_validated():
    rep = Report("t")
    rep.add("a", {"total": 1.0})
    with pytest.raises(ValueError, match="already has a row for 'a'"):
        rep.add("a", {"total": 2.0})
    with pytest.raises(ValueError, match="metric 'total' must be a number"):
        rep.add("b", {"total": "high"})
    with pytest.raises(ValueError, match="infinite"):
        rep.add("c", {"total": math.inf})
    with pytest.raises(ValueError, match="no rows"):
        Report("empty").to_json("unused.json")


def test_to_json_is_one_flat_object_in_normalized_units(tmp_path):
    gt = chain(5)
    rep = rig_report([("near", chain(5, x=0.01), gt), ("same", gt, gt), ("failed", None, gt)])
    path = tmp_path / "out" / "rig.json"
    rep.to_json(path, extra={"mean_tokens": 21})
    data = json.loads(path.read_text())
    assert all(isinstance(v, (int, float)) for v in data.values())  # flat, no nesting
    for key in RIG_KEYS + ("count", "valid_rate", "mean_tokens"):
        assert key in data
    assert data["count"] == 3 and data["valid_rate"] == pytest.approx(2 / 3)
    assert data["cd_j2j"] == pytest.approx(0.005)  # mean of 0.01 and 0 (failed one skipped)
    assert data["total"] == pytest.approx((topo_total(chain(5, x=0.01), gt) + 5 + 0) / 3)


def topo_total(p, g):
    return skeleton_report_row(p, g)["total"]


def test_json_writes_null_for_a_mean_defined_nowhere(tmp_path):
    rep = Report("t")
    rep.add("a", skeleton_report_row(None, chain(3)))
    rep.to_json(tmp_path / "r.json")
    data = json.loads((tmp_path / "r.json").read_text())
    assert data["cd_j2j"] is None and data["total"] == 0


def test_table_prints_percent_and_points():
    rep = Report("demo")
    rep.add(
        "x",
        {"cd_j2j": 0.02572, "iou": 0.82806, "total": 4.25, "tree_edit_distance": 3, "avg_l1": 0.44},
    )
    text = rep.table(per_character=True)
    assert "CD-J2J%" in text and "2.572" in text and "82.806" in text
    assert "4.250" in text and "3.00" in text and "0.44" in text
    assert text.splitlines()[-1].startswith("mean")
    rep.add("y", {"cd_j2j": math.nan})
    assert "n/a" in rep.table(per_character=True)


def test_skeleton_report_row_has_every_rig_metric():
    gt = chain(4)
    row = skeleton_report_row(chain(4, x=0.02), gt)
    assert set(row) == set(RIG_KEYS) | {"valid"}
    assert row["cd_j2j"] == pytest.approx(0.02) and row["iou"] == 1 and row["valid"] == 1
    failed = skeleton_report_row(None, gt)
    assert failed["total"] == 0 and failed["valid"] == 0 and math.isnan(failed["iou"])


def test_rows_json_round_trip(tmp_path):
    rep = rig_report([("a", chain(3, x=0.01), chain(3)), ("b", None, chain(3))], title="run")
    rep.rows_to_json(tmp_path / "rows.json")
    back = Report.from_rows_json(tmp_path / "rows.json")
    assert back.title == "run" and back.ids == rep.ids
    assert np.array_equal(back.column("cd_j2j"), rep.column("cd_j2j"), equal_nan=True)
    (tmp_path / "bad.json").write_text('{"cd_j2j": 0.1}')
    with pytest.raises(ValueError, match="not a report rows file"):
        Report.from_rows_json(tmp_path / "bad.json")


# ---------------------------------------------------------------------- paired bootstrap
def test_bootstrap_constant_shift_and_determinism():
    a = np.linspace(0, 1, 20)
    assert paired_bootstrap(a, a + 0.1) == pytest.approx((0.1, 0.1, 0.1))
    rng = np.random.default_rng(0)
    x = rng.normal(size=50)
    y = x + rng.normal(0.5, 1.0, size=50)
    first = paired_bootstrap(x, y, n=2000, seed=3)
    assert first == paired_bootstrap(x, y, n=2000, seed=3)
    diff, lo, hi = first
    assert diff == pytest.approx(np.mean(y - x)) and lo < diff < hi
    assert hi - lo == pytest.approx(2 * 1.96 * np.std(y - x) / np.sqrt(50), rel=0.2)


def test_bootstrap_coverage_of_the_true_change():
    rng = np.random.default_rng(1)
    hits = 0
    for seed in range(40):
        a = rng.normal(size=30)
        b = a + rng.normal(0.2, 0.5, size=30)
        _, lo, hi = paired_bootstrap(a, b, n=1000, seed=seed)
        hits += lo <= 0.2 <= hi
    assert hits >= 32  # ~95 % nominal; allow sampling noise


def test_bootstrap_on_reports_aligns_by_id_and_skips_nan():
    ra, rb = Report("a"), Report("b")
    for i, v in enumerate([0.1, 0.2, math.nan, 0.4]):
        ra.add(f"c{i}", {"total": v})
    for i in (3, 2, 1, 0):  # another order
        rb.add(f"c{i}", {"total": [0.3, 0.5, 0.9, 0.5][i]})
    diff, _, _ = paired_bootstrap(ra, rb, key="total", n=500)
    assert diff == pytest.approx(np.mean([0.2, 0.3, 0.1]))
    rc = Report("c")
    rc.add("other", {"total": 1.0})
    with pytest.raises(ValueError, match="different characters"):
        paired_bootstrap(ra, rc, key="total")
    with pytest.raises(ValueError, match="key of the metric"):
        paired_bootstrap(ra, rb)
    with pytest.raises(ValueError, match="one length"):
        paired_bootstrap([1, 2], [1, 2, 3])


def test_the_paired_bootstrap_agrees_with_scipys():
    from scipy.stats import bootstrap

    rng = np.random.default_rng(3)
    a = rng.normal(3.2, 0.4, 128)
    b = a + rng.normal(0.05, 0.3, 128)
    diff, lo, hi = paired_bootstrap(a, b, n=20_000, seed=1)
    ref = bootstrap(
        (b - a,), np.mean, n_resamples=20_000, method="percentile", random_state=2
    ).confidence_interval
    assert diff == pytest.approx(float(np.mean(b - a)))
    # two Monte Carlo estimates of the same percentile interval: equal within their noise
    width = hi - lo
    assert abs(lo - ref.low) < 0.03 * width and abs(hi - ref.high) < 0.03 * width


# ---------------------------------------------------------------------- the metric registry
def test_every_reported_key_is_registered_once_with_a_direction():
    from autoconnect_lite.scoring import registry as reg

    tuples = [
        reg.RIG_KEYS,
        reg.SKIN_KEYS,
        reg.SKIN_TABLE_KEYS,
        reg.RIG_TABLE_KEYS,
        reg.TOKEN_TABLE_KEYS,
        reg.FAMILY_KEYS,
        reg.RIG_CHANGE_KEYS,
        reg.SKIN_CHANGE_KEYS,
    ]
    for keys in tuples:
        assert set(keys) <= set(reg.METRICS), set(keys) - set(reg.METRICS)
    for key in reg.RIG_CHANGE_KEYS + reg.SKIN_CHANGE_KEYS:  # a change has a verdict
        assert reg.METRICS[key].lower_is_better is not None, key
    assert reg.is_better("cd_j2j", -0.01) and reg.is_better("total", 0.1)
    assert reg.is_better("outside_rate", -0.1)  # fewer joints outside the mesh
    assert not reg.is_better("precision", -0.01)
    with pytest.raises(ValueError, match="no better direction"):
        reg.is_better("joint_ratio", 0.1)
    with pytest.raises(KeyError, match="unknown metric 'cd'"):
        reg.metric("cd")


def test_the_table_prints_what_the_registry_says():
    rep = Report("demo")
    rep.add("a", {"cd_j2j": 0.0123, "total": 4.25, "tree_edit_distance": 3.0, "avg_l1": 0.123456})
    lines = rep.table().splitlines()
    assert lines[1].split() == ["CD-J2J%", "TED", "Reward", "avgL1"]
    assert lines[2].split() == ["mean", "1.230", "3.00", "4.250", "0.1235"]


def test_paired_change_is_the_bootstrap_and_the_relative_change():
    rng = np.random.default_rng(1)
    a = rng.random(30)
    b = a + rng.normal(0.1, 0.05, 30)
    entry = paired_change(a, b, n=500, relative=True)
    d, lo, hi = paired_bootstrap(a, b, n=500)
    rel, rlo, rhi = paired_relative_change(a, b, n=500)
    assert entry == {
        "mean_change": d,
        "low": lo,
        "high": hi,
        "relative_change": rel,
        "relative_low": rlo,
        "relative_high": rhi,
    }
    assert lo < d < hi and d == pytest.approx(0.1, abs=0.03)
    ra, rb = Report("a"), Report("b")
    for i, (x, y) in enumerate(zip(a, b, strict=True)):
        ra.add(str(i), {"total": x})
        rb.add(str(i), {"total": y})
    assert paired_change(ra, rb, n=500, key="total") == {"mean_change": d, "low": lo, "high": hi}
    change = PairedChange.from_entry("a", "b", "total", entry, 30)
    assert change.verdict() == "better" and "+0.1" in str(change)
