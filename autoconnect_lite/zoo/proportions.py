"""Varied proportions (``make_character(..., shape="varied")``): stylized body plans.

Real characters are rarely built like the zoo's base bipeds. Game characters have large
stylized heads (a chibi's head is a third to a half of its height), short or long limbs
and torsos, and are modelled in a T or an A pose; cartoon animals have big heads, stubby
or long legs, long necks and tails. A family builder takes a :class:`Proportions`:
multipliers of its base parameters, applied where each parameter is drawn (1 keeps the
base value, and ``x * 1.0 == x`` exactly, so :data:`BASE` builds the base character bit for
bit), and for bipeds an arm pose that replaces the drawn one.

:func:`draw_proportions` draws a family's varied proportions from the shape knob's own
random stream (see :mod:`.generate`), so the base character's draws are not disturbed.
Bipeds are drawn along one stylization axis ``t ~ U(0, 1)``: ``t = 0`` is a realistic or
heroic figure (head 1x, limbs up to 1.3x), ``t = 1`` a chibi (head 3x, legs about 0.4x,
short torso and neck), with independent jitter around it.

Lesson 00 tours the base zoo; the varied shape is not in a lesson yet (its measures
beside the real characters are in ``data_samples/README.md``).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Proportions:
    """Multipliers of a family's base parameters (1 = the base value).

    Attributes
    ----------
    head : float
        Head size (a biped's and a quadruped's head radius, a fish's head length, a
        spider's head, an octopus's mantle).
    neck : float
        Neck length.
    torso : float
        Trunk length (a biped's torso, a quadruped's body, a snake's length, a spider's
        abdomen).
    girth : float
        Thickness of the body and limbs.
    arms : float
        Arm, wing, fin or tentacle length.
    legs : float
        Leg length.
    tail : float
        Tail (or tail fin) length.
    arm_pose : str or None
        Bipeds: ``"t_pose"`` or ``"a_pose"`` replaces the drawn arm pose; ``None`` keeps it.
    """

    head: float = 1.0
    neck: float = 1.0
    torso: float = 1.0
    girth: float = 1.0
    arms: float = 1.0
    legs: float = 1.0
    tail: float = 1.0
    arm_pose: str | None = None


#: The base characters' proportions.
BASE = Proportions()


def _log_uniform(rng: np.random.Generator, lo: float, hi: float) -> float:
    """A factor between ``lo`` and ``hi``, uniform in its logarithm (as likely halved as
    doubled)."""
    return float(np.exp(rng.uniform(np.log(lo), np.log(hi))))


def _biped(rng: np.random.Generator) -> Proportions:
    t = rng.uniform()  # stylization: 0 realistic or heroic, 1 chibi
    arm_pose = (("t_pose", "a_pose", None))[rng.choice(3, p=[0.4, 0.35, 0.25])]
    return Proportions(
        head=float(np.clip(1.0 + 2.0 * t + rng.normal(scale=0.15), 1.0, 3.0)),
        neck=(1.0 - 0.5 * t) * rng.uniform(0.85, 1.15),
        torso=(1.0 - 0.4 * t) * rng.uniform(0.85, 1.2),
        girth=rng.uniform(0.85, 1.4),
        arms=(1.0 - 0.55 * t) * rng.uniform(0.75, 1.25),
        legs=(1.0 - 0.6 * t) * rng.uniform(0.85, 1.3),
        tail=_log_uniform(rng, 0.6, 1.5),
        arm_pose=arm_pose,
    )


def _four_legged(rng: np.random.Generator) -> Proportions:
    """Quadrupeds and dragons: big heads, stubby to long legs, long necks and tails."""
    return Proportions(
        head=_log_uniform(rng, 1.0, 2.2),
        neck=_log_uniform(rng, 0.6, 1.5),
        torso=_log_uniform(rng, 0.7, 1.3),
        girth=rng.uniform(0.85, 1.35),
        arms=_log_uniform(rng, 0.7, 1.4),
        legs=_log_uniform(rng, 0.55, 1.5),
        tail=_log_uniform(rng, 0.5, 1.6),
    )


def _bird(rng: np.random.Generator) -> Proportions:
    return Proportions(
        head=_log_uniform(rng, 1.0, 2.0),
        neck=_log_uniform(rng, 0.6, 1.5),
        girth=rng.uniform(0.85, 1.3),
        arms=_log_uniform(rng, 0.6, 1.4),
        legs=_log_uniform(rng, 0.6, 1.6),
        tail=_log_uniform(rng, 0.6, 1.6),
    )


def _fish(rng: np.random.Generator) -> Proportions:
    return Proportions(
        head=_log_uniform(rng, 0.8, 1.5),
        girth=_log_uniform(rng, 0.8, 1.6),
        arms=_log_uniform(rng, 0.7, 1.6),
        tail=_log_uniform(rng, 0.7, 1.6),
    )


def _snake(rng: np.random.Generator) -> Proportions:
    return Proportions(
        head=_log_uniform(rng, 1.0, 1.8),
        torso=_log_uniform(rng, 0.7, 1.3),
        girth=_log_uniform(rng, 0.8, 1.5),
    )


def _spider(rng: np.random.Generator) -> Proportions:
    return Proportions(
        head=_log_uniform(rng, 1.0, 1.8),
        torso=_log_uniform(rng, 0.7, 1.5),
        girth=rng.uniform(0.8, 1.4),
        legs=_log_uniform(rng, 0.6, 1.5),
    )


def _octopus(rng: np.random.Generator) -> Proportions:
    return Proportions(
        head=_log_uniform(rng, 0.8, 1.7),
        girth=rng.uniform(0.8, 1.4),
        arms=_log_uniform(rng, 0.6, 1.4),
    )


#: Family name -> the draw of its varied proportions.
DRAWS: dict[str, Callable[[np.random.Generator], Proportions]] = {
    "biped": _biped,
    "quadruped": _four_legged,
    "bird": _bird,
    "fish": _fish,
    "snake": _snake,
    "spider": _spider,
    "octopus": _octopus,
    "dragon": _four_legged,
}


def draw_proportions(family: str, rng: np.random.Generator) -> Proportions:
    """A family's varied proportions, drawn from ``rng`` (the shape knob's stream).

    Examples
    --------
    >>> p = draw_proportions("biped", np.random.default_rng(0))
    >>> 1.0 <= p.head <= 3.0 and p.arm_pose in ("t_pose", "a_pose", None)
    True
    """
    return DRAWS[family](rng)
