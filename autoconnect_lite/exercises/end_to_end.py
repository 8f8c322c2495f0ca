"""Checks of lesson 06's exercises: taking results back to the input's frame (DESIGN §1)
and linear blend skinning of one vertex (DESIGN §7).

- :func:`check_to_input_frame`: ``my_to_input_frame(points, vertices)`` against
  ``normalize(mesh)``'s :meth:`~autoconnect_lite.Similarity.invert`;
- :func:`check_lbs_vertex`: ``my_lbs_vertex(x, w, matrices)`` against
  :func:`autoconnect_lite.lbs.linear_blend_skinning`.

Explained in lesson 06.
"""

from __future__ import annotations

import numpy as np
import trimesh

from ..character import normalize
from ..lbs import linear_blend_skinning, random_rotations, skinning_matrices
from .cases import zoo_character
from .checking import Case, CheckResult, Exercise, compare_arrays, run_cases


def check_to_input_frame(my_to_input_frame) -> CheckResult:
    """Check ``my_to_input_frame(points, vertices) -> (N, 3)``: normalized-frame points
    mapped back to the frame of the mesh whose vertices are ``vertices``."""
    rng = np.random.default_rng(0)
    zoo_vertices = zoo_character("quadruped", 4).vertices
    inputs = [
        (
            "a zoo quadruped in centimetres, moved to (40, -25, 90) as in the lesson",
            zoo_vertices * 180.0 + [40.0, -25.0, 90.0],
        ),
        (
            "a box longest along y, far from the origin",
            rng.uniform([-1, -7, 3], [1, 5, 4], size=(300, 3)),
        ),
        (
            "a box longest along z, all coordinates negative",
            rng.uniform([-30, -20, -90], [-25, -18, -10], size=(50, 3)),
        ),
        ("an already normalized mesh", zoo_vertices),
    ]
    cases = []
    for what, vertices in inputs:
        points = rng.uniform(-0.5, 0.5, size=(20, 3))
        _, _, similarity = normalize(trimesh.Trimesh(vertices, process=False))
        cases.append(Case(what, (points, vertices), similarity.invert(points)))

    def compare(got, expected, case):
        scale = np.abs(case.args[1]).max()
        return compare_arrays(got, expected, atol=1e-9 * max(scale, 1.0), what="point, axis")

    return run_cases(
        "Exercise 06.1 (back to the input's frame)",
        my_to_input_frame,
        cases,
        compare,
        f"my_to_input_frame inverts normalize on {len(cases)} meshes (centimetres, boxes "
        "longest along y or z, negative coordinates, an already normalized mesh).",
    )


def check_lbs_vertex(my_lbs_vertex) -> CheckResult:
    """Check ``my_lbs_vertex(x, w, matrices) -> (3,)`` on vertices of a zoo character in
    random poses, the rest pose, and a vertex owned by one joint."""
    rng = np.random.default_rng(1)
    character = zoo_character("biped", 7)
    sk, W, V = character.skeleton, character.weights, character.vertices
    blended = int(np.argmax((W > 0.05).sum(axis=1)))  # a vertex of several joints
    owned = int(np.argmax(W.max(axis=1)))  # a vertex of one joint
    rest = np.tile(np.eye(3), (sk.n_joints, 1, 1))
    inputs = [
        ("the rest pose (every M_j the identity)", blended, rest),
        ("a vertex owned by one joint, a random pose", owned, random_rotations(sk.n_joints, rng)),
    ]
    for k in range(4):
        v = blended if k == 0 else int(rng.integers(len(V)))
        inputs.append((f"vertex {v}, random pose #{k + 1}", v, random_rotations(sk.n_joints, rng)))
    cases = []
    for case, v, rotations in inputs:
        expected = linear_blend_skinning(V[v : v + 1], sk, W[v : v + 1], rotations)[0]
        joints = int((W[v] > 0).sum())
        what = f"{case}, weights on {joints} joint{'s' if joints > 1 else ''}"
        args = (V[v].copy(), W[v].copy(), skinning_matrices(sk, rotations))
        cases.append(Case(what, args, expected))
    return run_cases(
        "Exercise 06.2 (linear blend skinning of one vertex)",
        my_lbs_vertex,
        cases,
        lambda got, expected, case: compare_arrays(got, expected, atol=1e-9, what="axis"),
        f"my_lbs_vertex equals lbs.linear_blend_skinning on {len(cases)} vertices and poses "
        "(the rest pose, one joint, several joints).",
    )


EXERCISES = (
    Exercise("06", "my_to_input_frame", "back to the input's frame", check_to_input_frame),
    Exercise("06", "my_lbs_vertex", "linear blend skinning of one vertex", check_lbs_vertex),
)
