"""Shared fixtures: a small hand-made character, the shared real rigs when present, and the
repository's tools loaded as modules."""

from __future__ import annotations

import importlib.util
import sys

import numpy as np
import pytest
import trimesh

from autoconnect_lite import Character, Skeleton
from autoconnect_lite.paths import REPO_ROOT, real_rigs_dir


def load_tool(name: str):
    """``tools/<name>.py`` as a module, registered in ``sys.modules`` under ``name`` (a
    dataclass, or a worker process, looks its module up by name)."""
    spec = importlib.util.spec_from_file_location(name, REPO_ROOT / "tools" / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    return module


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


def handmade_preference_set(model):
    """Two zoo characters, each with one pair: its ground truth (reward 5) preferred over
    ``model``'s greedy output (scored), on 256 points (the data cache must be set, e.g. by
    the ``cache`` fixture)."""
    from autoconnect_lite.dpo.preferences import PreferenceSet
    from autoconnect_lite.pretrain.data import cached_character_set
    from autoconnect_lite.pretrain.sample import decode_prediction, generate
    from autoconnect_lite.reward import RewardModel
    from autoconnect_lite.tokenizer import make_tokenizer

    tokenizer = make_tokenizer("autoconnect")
    data = cached_character_set(2, 0, progress=False)
    pts = np.concatenate([data.points[:, :256], data.normals[:, :256]], axis=2).astype(np.float32)
    gts = [tokenizer.encode(data.skeleton(c)) for c in range(2)]
    bads = generate(model, pts, 1)
    width = max(len(s) for s in gts + bads)
    pad = lambda s: s + [tokenizer.PAD] * (width - len(s))
    rewards = np.array(
        [
            [
                5.0,
                RewardModel(data.skeleton(c)).totals(
                    [decode_prediction(bads[c], tokenizer).skeleton]
                )[0],
            ]
            for c in range(2)
        ]
    )
    return PreferenceSet(
        families=data.families,
        seeds=data.seeds,
        points=pts,
        gt_tokens=np.array([pad(s) for s in gts]),
        candidate_tokens=np.array([[pad(gts[c]), pad(bads[c])] for c in range(2)]),
        rewards=rewards,
        pairs=np.array([[0, 0, 1], [1, 0, 1]]),
        pad=tokenizer.PAD,
        config={"threshold": 3.0, "margin": 0.5},
    )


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
