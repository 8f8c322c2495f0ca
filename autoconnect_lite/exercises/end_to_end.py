"""Checks of lesson 06's exercises: the volumetric geodesic's shortest paths inside the solid
(the distances the lesson's creature is skinned with), taking results back to the input's
frame (DESIGN §1) and linear blend skinning of one vertex (DESIGN §7).

- :func:`check_solid_distances`: ``my_solid_distances(solid, pitch, start)`` against
  :func:`autoconnect_lite.skinning.geodesic.solid_distances` (the student's is the one
  ``rig_mesh(..., path_lengths=)`` skins the lesson's creature with);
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
from ..skinning.geodesic import solid_distances, voxelize
from .cases import zoo_character
from .checking import Case, CheckResult, Exercise, compare_arrays, run_cases


def _starts(solid: np.ndarray, voxels: list[tuple[tuple[int, int, int], float]]) -> np.ndarray:
    """A (1, N) start row: ``inf`` but at the given (voxel index, start length) pairs."""
    number = {tuple(int(i) for i in c): n for n, c in enumerate(np.argwhere(solid))}
    row = np.full((1, int(solid.sum())), np.inf)
    for voxel, length in voxels:
        row[0, number[voxel]] = length
    return row


def check_solid_distances(my_solid_distances) -> CheckResult:
    """Check ``my_solid_distances(solid, pitch, start) -> (K, N)`` shortest-path lengths
    inside the solid: a bar, a U whose path must go round, diagonal steps in a cube, two
    starts of different lengths, a part no path reaches, several fields at once, and the
    voxels of a zoo character."""
    rng = np.random.default_rng(3)
    bar = np.zeros((7, 3, 3), dtype=bool)
    bar[1:6, 1, 1] = True
    u = np.zeros((7, 7, 3), dtype=bool)
    u[1:6, 1, 1] = u[1:6, 5, 1] = u[5, 1:6, 1] = True  # two arms joined at x = 5
    cube = np.ones((3, 3, 3), dtype=bool)
    apart = np.zeros((8, 3, 3), dtype=bool)
    apart[0:3, 1, 1] = apart[5:8, 1, 1] = True  # two bars, two voxels apart
    blob = rng.uniform(size=(6, 6, 6)) < 0.7
    n_blob = int(blob.sum())
    several = np.full((3, n_blob), np.inf)
    for k in range(3):
        chosen = rng.choice(n_blob, size=k + 1, replace=False)
        several[k, chosen] = rng.uniform(0, 0.5, k + 1)
    creature = voxelize(zoo_character("quadruped", 4).mesh, 12)
    n_creature = int(creature.solid.sum())
    creature_start = np.full((2, n_creature), np.inf)
    creature_start[0, 0] = 0.0
    creature_start[1, rng.choice(n_creature, 3, replace=False)] = [0.01, 0.02, 0.0]
    inputs = [
        (
            "a bar of 5 voxels, pitch 1, the path starting at one end",
            bar,
            1.0,
            _starts(bar, [((1, 1, 1), 0.0)]),
        ),
        (
            "a U of pitch 0.1: from one arm's tip to the other's the path goes round the bend",
            u,
            0.1,
            _starts(u, [((1, 1, 1), 0.0)]),
        ),
        (
            "a 3 x 3 x 3 cube from a corner, pitch 0.5: diagonal steps are sqrt 2 and sqrt 3 long",
            cube,
            0.5,
            _starts(cube, [((0, 0, 0), 0.0)]),
        ),
        (
            "two start voxels of start lengths 0.3 and 2 (the shorter total wins)",
            bar,
            1.0,
            _starts(bar, [((1, 1, 1), 0.3), ((5, 1, 1), 2.0)]),
        ),
        (
            "two separate bars, the start in one: the other is unreachable (inf)",
            apart,
            1.0,
            _starts(apart, [((1, 1, 1), 0.25)]),
        ),
        ("a random blob, 3 fields at once (1, 2 and 3 start voxels)", blob, 0.2, several),
        (
            "a zoo quadruped voxelized at 12 (geodesic.voxelize), 2 fields",
            creature.solid,
            creature.pitch,
            creature_start,
        ),
    ]
    cases = [
        Case(what, (solid, pitch, start), solid_distances(solid, pitch, start))
        for what, solid, pitch, start in inputs
    ]
    return run_cases(
        "Exercise 06.1 (the volumetric geodesic's paths inside the solid)",
        my_solid_distances,
        cases,
        lambda got, expected, case: compare_arrays(got, expected, atol=1e-9, what="(field, voxel)"),
        f"my_solid_distances equals geodesic.solid_distances on {len(cases)} solids (a bar, a "
        "U, diagonal steps, two starts, an unreachable part, several fields, a zoo character).",
    )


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
        "Exercise 06.2 (back to the input's frame)",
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
        "Exercise 06.3 (linear blend skinning of one vertex)",
        my_lbs_vertex,
        cases,
        lambda got, expected, case: compare_arrays(got, expected, atol=1e-9, what="axis"),
        f"my_lbs_vertex equals lbs.linear_blend_skinning on {len(cases)} vertices and poses "
        "(the rest pose, one joint, several joints).",
    )


EXERCISES = (
    Exercise(
        "06",
        "my_solid_distances",
        "the volumetric geodesic's paths inside the solid",
        check_solid_distances,
    ),
    Exercise("06", "my_to_input_frame", "back to the input's frame", check_to_input_frame),
    Exercise("06", "my_lbs_vertex", "linear blend skinning of one vertex", check_lbs_vertex),
)
