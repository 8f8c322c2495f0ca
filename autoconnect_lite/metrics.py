"""Skeleton metrics (DESIGN §4): the documented path of :mod:`autoconnect_lite.scoring.metrics`.

``from autoconnect_lite import metrics`` or ``from autoconnect_lite.metrics import cd_j2j``
gives the names below; the code, its docstrings and tests are in
:mod:`autoconnect_lite.scoring.metrics` (lesson 03's package).
"""

from .scoring.metrics import (
    BONE_SAMPLE_SPACING,
    DEFAULT_TAU,
    EditOperation,
    JointMatching,
    SkeletonGeometry,
    as_geometry,
    bone_samples,
    cd_b2b,
    cd_j2b,
    cd_j2j,
    check_tau,
    hierarchical_jaccard,
    hierarchical_jaccard_terms,
    joint_matching_scores,
    one_way_distance,
    tree_edit_distance,
    tree_edit_script,
)

__all__ = [
    "BONE_SAMPLE_SPACING",
    "DEFAULT_TAU",
    "EditOperation",
    "JointMatching",
    "SkeletonGeometry",
    "as_geometry",
    "bone_samples",
    "cd_b2b",
    "cd_j2b",
    "cd_j2j",
    "check_tau",
    "hierarchical_jaccard",
    "hierarchical_jaccard_terms",
    "joint_matching_scores",
    "one_way_distance",
    "tree_edit_distance",
    "tree_edit_script",
]
