"""The grammar of Auto-Connect token sequences, as an incremental state machine.

Fed a valid prefix one token at a time, :class:`AutoConnectGrammar` knows which tokens may
come next (a boolean mask over the vocabulary), so a sampler can only ever write sequences
that decode to a connected tree (constrained decoding). Each step is O(1): the machine keeps
a handful of counters and never re-parses the prefix.

The rules (DESIGN §3), for a sequence ``BOS, x y z, E2, level 1, level 2, …, EOS``:

- after ``BOS`` come the root's three coordinates, then ``E2`` (the root level has one joint);
- coordinates come in triples: after the first coordinate of a joint, two more follow;
- level ``l + 1`` lists, for each joint of level ``l`` in emission order, its children
  (triples) closed by ``E1``; ``E2`` is allowed only once every joint of level ``l`` has
  been closed, and is then the only token allowed;
- a level whose joints all end with no children must not be written, so the last ``E1`` of
  a level is refused while that level has no joint yet;
- ``EOS`` is allowed only right after an ``E2``; after ``EOS`` only ``PAD``.

Budgets: with ``max_joints`` and/or ``max_length`` set, a token is allowed only when the
shortest way to finish from the state it leads to fits both budgets. Moves along that
shortest completion never break a budget, so a budgeted machine never reaches a state from
which the sequence cannot close in time (and its mask is never empty before ``EOS``).

Explained in lesson 01.
"""

from __future__ import annotations

import operator
from typing import TYPE_CHECKING

import numpy as np

from .common import LevelCounter, TokenizationError

if TYPE_CHECKING:
    from .autoconnect import AutoConnectTokenizer

# phases of the machine
_START, _ROOT, _ROOT_E2, _AFTER_E2, _SEGMENT, _LEVEL_E2, _DONE = range(7)
_AXES = "xyz"


class AutoConnectGrammar:
    """Incremental grammar of Auto-Connect sequences (DESIGN §3).

    A fresh machine expects ``BOS``. Call :meth:`allowed_mask` for the allowed next tokens
    and :meth:`feed` to consume one.

    Parameters
    ----------
    tokenizer : AutoConnectTokenizer
        Gives the vocabulary layout (``n_bins``, ``E1``, ``E2``, ``BOS``, ``EOS``, ``PAD``,
        ``vocab_size``).
    max_joints : int, optional
        Most joints the sequence may hold (at least 1). The mask forces the sequence to
        close before it would exceed the budget.
    max_length : int, optional
        Most tokens the sequence may hold, ``BOS`` and ``EOS`` included (at least 6, the
        length of a one-joint skeleton).

    Attributes
    ----------
    done : bool
        ``EOS`` has been consumed.
    n_joints : int
        Joints whose three coordinates have been consumed.
    position : int
        Tokens consumed so far (trailing ``PAD`` not counted).

    Examples
    --------
    >>> from autoconnect_lite.tokenizer import AutoConnectTokenizer
    >>> tok = AutoConnectTokenizer()
    >>> g = AutoConnectGrammar(tok)
    >>> for t in [tok.BOS, 64, 64, 10, tok.E2]:
    ...     g.feed(t)
    >>> bool(g.allowed_mask()[tok.EOS]), bool(g.allowed_mask()[tok.E1])
    (True, False)
    """

    __slots__ = (
        "_BOS",
        "_E1",
        "_E2",
        "_EOS",
        "_PAD",
        "_V",
        "_closed",
        "_coord",
        "_first",
        "_level",
        "_levels",
        "_members",
        "_n",
        "_parents",
        "_phase",
        "max_joints",
        "max_length",
        "n_joints",
        "position",
    )  # fmt: skip

    def __init__(
        self,
        tokenizer: AutoConnectTokenizer,
        max_joints: int | None = None,
        max_length: int | None = None,
    ):
        self._n = int(tokenizer.n_bins)
        self._E1, self._E2 = int(tokenizer.E1), int(tokenizer.E2)
        self._BOS, self._EOS, self._PAD = int(tokenizer.BOS), int(tokenizer.EOS), int(tokenizer.PAD)
        self._V = int(tokenizer.vocab_size)
        self.max_joints = _check_budget("max_joints", max_joints, 1)
        self.max_length = _check_budget("max_length", max_length, 6)
        self._phase = _START
        self._coord = 0  # coordinates of the current joint consumed (0, 1 or 2)
        self._level = 0  # level of the segment being written (or just closed by E2)
        self._parents = 1  # joints of the previous level: parents to close in this segment
        self._first = 0  # index of the first of those parents
        self._closed = 0  # of those, closed with E1 so far
        self._members = 0  # joints written in the current level
        self.n_joints = 0
        self.position = 0
        self._levels = LevelCounter(tokenizer)

    # ------------------------------------------------------------------ queries
    @property
    def done(self) -> bool:
        """``EOS`` has been consumed."""
        return self._phase == _DONE

    @property
    def level(self) -> int:
        """Level id (DESIGN §3) that the next token will carry.

        Right after an ``E2`` the next token opens the next level, so this is one more than
        the level just closed; the one exception is ``EOS``, which carries the level just
        closed (the deepest). :meth:`level_of` gives the exact id of any token. After
        ``EOS`` the next token is padding, level 0.
        """
        return self._levels.level

    def level_of(self, token: int) -> int:
        """Level id that ``token`` would carry if fed now (see :attr:`level`)."""
        return self._levels.level_of(token)

    def allowed_mask(self) -> np.ndarray:
        """Which tokens may come next.

        Returns
        -------
        (vocab_size,) array of bool
            ``True`` for every allowed next token. Never all ``False``: after ``EOS`` only
            ``PAD`` is allowed.
        """
        mask = np.zeros(self._V, dtype=bool)
        coord, e1, e2, eos, bos = self._allowed_kinds()
        if coord:
            mask[: self._n] = True
        mask[self._E1] = e1
        mask[self._E2] = e2
        mask[self._EOS] = eos
        mask[self._BOS] = bos
        mask[self._PAD] = self._phase == _DONE
        return mask

    def is_allowed(self, token: int) -> bool:
        """Whether ``token`` may come next (the same answer as ``allowed_mask()[token]``)."""
        coord, e1, e2, eos, bos = self._allowed_kinds()
        if 0 <= token < self._n:
            return coord
        if token == self._E1:
            return e1
        if token == self._E2:
            return e2
        if token == self._EOS:
            return eos
        if token == self._BOS:
            return bos
        return token == self._PAD and self._phase == _DONE

    def expected(self) -> str:
        """A phrase saying what may come next, for error messages."""
        p = self._phase
        if p == _START:
            return "BOS"
        if p == _ROOT:
            return f"the {_AXES[self._coord]} coordinate of the root (a bin 0 … {self._n - 1})"
        if p in (_ROOT_E2, _LEVEL_E2):
            return f"E2 closing level {self._level}"
        if p == _DONE:
            return "PAD or the end of the sequence (EOS was already written)"
        coord, e1, *_ = self._allowed_kinds()
        if p == _AFTER_E2:
            if not coord:
                return "EOS (the budget leaves no room for another level)"
            first = "a coordinate bin or E1" if e1 else "a coordinate bin; E1 would leave it empty"
            return f"EOS or the first token of level {self._level + 1} ({first})"
        # _SEGMENT
        joint = f"joint {self.n_joints}"
        if self._coord:
            return f"the {_AXES[self._coord]} coordinate of {joint} (a bin 0 … {self._n - 1})"
        parent = f"joint {self._first + self._closed}"
        options = []
        if coord:
            options.append(f"the x coordinate of a child of {parent}")
        if e1:
            options.append(f"E1 closing the children of {parent}")
        text = " or ".join(options)
        if not e1:
            text += f" (not E1: level {self._level} would be empty)"
        return text

    # ------------------------------------------------------------------ transitions
    def feed(self, token: int) -> None:
        """Consume one token.

        Raises
        ------
        TokenizationError
            When ``token`` is not allowed here; the message names the position and what
            was expected.
        """
        try:
            t = operator.index(token)
        except TypeError:
            raise TokenizationError(
                f"position {self.position}: token {token!r} is not an integer id"
            ) from None
        if not self.is_allowed(t):
            raise TokenizationError(
                f"position {self.position}: got {self.token_name(t)}, expected {self.expected()}"
            )
        p = self._phase
        if p == _DONE:  # trailing padding
            return
        self._levels.feed(t)
        self.position += 1
        if p == _START:
            self._phase = _ROOT
        elif p == _ROOT:
            self._coord += 1
            if self._coord == 3:
                self._coord = 0
                self.n_joints = 1
                self._members = 1
                self._phase = _ROOT_E2
        elif p in (_ROOT_E2, _LEVEL_E2):  # t == E2
            self._first = self.n_joints - self._members
            self._parents, self._members = self._members, 0
            self._phase = _AFTER_E2
        elif p == _AFTER_E2:
            if t == self._EOS:
                self._phase = _DONE
                return
            self._level += 1
            self._closed = 0
            self._phase = _SEGMENT
            self._segment_step(t)
        else:
            self._segment_step(t)

    def _segment_step(self, t: int) -> None:
        if t == self._E1:
            self._closed += 1
            if self._closed == self._parents:
                self._phase = _LEVEL_E2
            return
        self._coord += 1
        if self._coord == 3:
            self._coord = 0
            self.n_joints += 1
            self._members += 1

    def copy(self) -> AutoConnectGrammar:
        """An independent machine in the same state (for beam search or look-ahead)."""
        other = object.__new__(AutoConnectGrammar)
        for name in AutoConnectGrammar.__slots__:
            setattr(other, name, getattr(self, name))
        other._levels = self._levels.copy()
        return other

    def token_name(self, t: int) -> str:
        """Readable name of token id ``t`` (``"coordinate bin 17"``, ``"E1"``, …)."""
        if 0 <= t < self._n:
            return f"coordinate bin {t}"
        names = {
            self._E1: "E1",
            self._E2: "E2",
            self._BOS: "BOS",
            self._EOS: "EOS",
            self._PAD: "PAD",
        }
        return names.get(t, f"id {t} (not in the vocabulary)")

    # ------------------------------------------------------------------ the rules
    def _fits(self, joints: int, tokens: int) -> bool:
        """Whether a completion holding ``joints`` joints and ``tokens`` tokens in all fits
        the budgets."""
        return (self.max_joints is None or joints <= self.max_joints) and (
            self.max_length is None or tokens <= self.max_length
        )

    def _allowed_kinds(self) -> tuple[bool, bool, bool, bool, bool]:
        """(coordinate, E1, E2, EOS, BOS) allowed next."""
        p = self._phase
        if p == _START:
            return False, False, False, False, True
        if p == _ROOT:
            return True, False, False, False, False
        if p in (_ROOT_E2, _LEVEL_E2):
            return False, False, True, False, False
        if p == _AFTER_E2:
            # Opening a new level commits to one more joint and, at the least, three
            # coordinates, one E1 per parent, E2 and EOS.
            more = self._fits(self.n_joints + 1, self.position + 3 + self._parents + 2)
            return more, more and self._parents > 1, False, True, False
        if p == _SEGMENT:
            if self._coord:
                return True, False, False, False, False
            left = self._parents - self._closed  # E1 still to write, this one included
            coord = self._fits(self.n_joints + 1, self.position + 3 + left + 2)
            e1 = left > 1 or self._members > 0
            return coord, e1, False, False, False
        return False, False, False, False, False  # done


def _check_budget(name: str, value, least: int) -> int | None:
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < least:
        raise ValueError(f"{name} must be an integer >= {least} or None, got {value!r}")
    return int(value)
