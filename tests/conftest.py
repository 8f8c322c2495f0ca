"""Shared fixtures: a small hand-made character, and the shared real rigs when present."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from autoconnect_lite import Character, Skeleton
from autoconnect_lite.paths import real_rigs_dir


def make_tube_character(n_joints: int = 4, radius: float = 0.08) -> Character:
    """A vertical tube (a capped cylinder) with a chain of ``n_joints`` joints up its axis
    and weights that blend linearly between neighbouring joints. Small (~300 vertices)."""
    height = 1.0
    mesh = trimesh.creation.capsule(height=height - 2 * radius, radius=radius, count=[16, 16])
    mesh.apply_translation([0, 0, height / 2 - mesh.bounds[:, 2].mean()])
    z = np.linspace(radius, height - radius, n_joints)
    joints = np.stack([np.zeros(n_joints), np.zeros(n_joints), z], axis=1)
    skeleton = Skeleton(
        joints, [-1] + list(range(n_joints - 1)), [f"bone_{i}" for i in range(n_joints)]
    )
    vz = np.clip(mesh.vertices[:, 2], z[0], z[-1])
    t = (vz - z[0]) / (z[-1] - z[0]) * (n_joints - 1)
    lo = np.minimum(np.floor(t).astype(int), n_joints - 2)
    frac = t - lo
    weights = np.zeros((len(mesh.vertices), n_joints))
    weights[np.arange(len(t)), lo] = 1 - frac
    weights[np.arange(len(t)), lo + 1] += frac
    return Character(mesh, skeleton, weights, family="tube")


@pytest.fixture
def cache(tmp_path, monkeypatch):
    """A fresh, empty data cache folder (``AUTOCONNECT_CACHE``) for one test."""
    monkeypatch.setenv("AUTOCONNECT_CACHE", str(tmp_path / "cache"))
    return tmp_path / "cache"


@pytest.fixture
def tube_character() -> Character:
    return make_tube_character()


@pytest.fixture
def real_rigs():
    """The real rigs' folder (``shared/real_rigs``, else the fetched cache); the test is
    skipped, saying why, when neither is there."""
    path = real_rigs_dir()
    if path is None:
        pytest.skip(
            "the real rigs are absent: real-rig tests need ../shared/real_rigs or "
            "`autoconnect-lite fetch-real-rigs`"
        )
    return path
