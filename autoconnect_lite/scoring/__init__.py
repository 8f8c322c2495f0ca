"""Scoring skeletons (lesson 03): the metrics, the topology-aware reward, reports of means
with bootstrap intervals, and controlled perturbations to study them.

- :mod:`.metrics`: CD-J2J/J2B/B2B, joint matching, tree edit distance, HJS (DESIGN §4);
- :mod:`.reward`: the 5-point topology-aware reward (DESIGN §5);
- :mod:`.reports`: per-character rows, means, paired bootstrap, the JSON of ``evaluate-*``;
- :mod:`.registry`: every reported metric once (label, unit, direction, format);
- :mod:`.perturb`: skeletons moved, pruned or re-wired by a known amount.

The documented paths ``autoconnect_lite.metrics`` and ``autoconnect_lite.reward`` name the
first two (DESIGN §0).

Explained in lesson 03.
"""
