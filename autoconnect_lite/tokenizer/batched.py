"""The Auto-Connect grammar and the level rule for a batch of sequences, as tensors.

:class:`BatchedGrammar` runs :class:`~.grammar.AutoConnectGrammar` (or, unconstrained, only
:class:`~.common.LevelCounter`) for B sequences at once. Its state is a handful of (B,)
integer tensors on the model's device, its mask a (B, V) boolean tensor, and its step a few
elementwise operations. So a decoding loop that uses it never copies anything to the host:
on a GPU the next step is queued while the last one still runs. It follows the same rules,
state for state (``tests/test_grammar.py`` feeds both machines the same streams and compares
every mask and level).

Unlike :class:`~.grammar.AutoConnectGrammar`, :meth:`BatchedGrammar.feed` does not check its
tokens: a check would have to read them on the host. The tokens must come from the mask (a
sampler that sets the forbidden logits to minus infinity), and padding must follow ``EOS``.

Explained in lesson 02 (constrained decoding).
"""

from __future__ import annotations

import torch

from .autoconnect import AutoConnectTokenizer
from .grammar import _AFTER_E2, _DONE, _LEVEL_E2, _ROOT, _ROOT_E2, _SEGMENT, _START

#: The state tensors, each (B,) int64, and their values before ``BOS``.
_STATE = {
    "phase": _START,
    "coord": 0,  # coordinates of the current joint consumed (0, 1 or 2)
    "level": 0,  # level of the segment being written (or just closed by E2)
    "parents": 1,  # joints of the previous level: parents to close in this segment
    "closed": 0,  # of those, closed with E1 so far
    "members": 0,  # joints written in the current level
    "n_joints": 0,
    "position": 0,  # tokens consumed (trailing PAD not counted)
    "e2_seen": 0,  # the level counter: E2 tokens consumed
    "ended": 0,  # the level counter: EOS consumed (0 or 1)
}


class BatchedGrammar:
    """B Auto-Connect grammars (or level counters) as tensors.

    Parameters
    ----------
    tokenizer : Tokenizer
        The vocabulary layout. Constrained: an Auto-Connect tokenizer (``n_bins``, ``E1``,
        ``E2``, ``BOS``, ``EOS``, ``PAD``, ``vocab_size``). Unconstrained: any tokenizer (only
        its ``EOS`` and optional ``E2`` are read).
    batch : int
        B, the number of sequences.
    device : str or torch.device
        Where the state lives (the model's device).
    constrained : bool
        ``True``: the Auto-Connect grammar, whose mask allows only the tokens that keep the
        prefix valid. ``False``: every token is allowed; only the levels are tracked.
    max_length : int, optional
        Most tokens a sequence may hold, ``BOS`` and ``EOS`` included (at least 6); the
        mask then forces it to close in time, as :class:`~.grammar.AutoConnectGrammar`'s.

    Examples
    --------
    >>> import torch
    >>> from autoconnect_lite.tokenizer import AutoConnectTokenizer
    >>> tok = AutoConnectTokenizer()
    >>> g = BatchedGrammar(tok, batch=2)
    >>> for t in (tok.BOS, 64, 64, 10, tok.E2):
    ...     _ = g.feed(torch.tensor([t, t]))
    >>> g.allowed_mask()[:, [tok.EOS, tok.E1]].tolist()
    [[True, False], [True, False]]
    """

    def __init__(
        self,
        tokenizer,
        batch: int,
        device="cpu",
        constrained: bool = True,
        max_length: int | None = None,
    ):
        if batch < 1:
            raise ValueError(f"batch must be >= 1, got {batch}")
        if max_length is not None and max_length < 6:
            raise ValueError(f"max_length must be at least 6 tokens, got {max_length}")
        self.constrained = bool(constrained)
        self.max_length = max_length
        self._V = int(tokenizer.vocab_size)
        self._EOS, self._PAD = int(tokenizer.EOS), int(tokenizer.PAD)
        e2 = getattr(tokenizer, "E2", None)
        self._E2 = None if e2 is None else int(e2)
        if self.constrained:
            self._n = int(tokenizer.n_bins)
            self._E1, self._BOS = int(tokenizer.E1), int(tokenizer.BOS)
        self._state = {
            name: torch.full((batch,), value, dtype=torch.long, device=device)
            for name, value in _STATE.items()
        }

    def __getattr__(self, name: str) -> torch.Tensor:
        state = self.__dict__.get("_state", {})
        if name in state:
            return state[name]
        raise AttributeError(name)

    # ------------------------------------------------------------------ queries
    @property
    def done(self) -> torch.Tensor:
        """(B,) bool: ``EOS`` has been consumed."""
        return self.ended.bool()

    def level_of(self, tokens: torch.Tensor) -> torch.Tensor:
        """(B,) level ids that ``tokens`` (B,) would carry if fed now (DESIGN §3: the number
        of ``E2`` before a token; ``EOS`` one less, never below 0; 0 after ``EOS``)."""
        if self._E2 is None:
            return torch.zeros_like(tokens)
        level = torch.where(self.done, 0, self.e2_seen)
        return torch.where((tokens == self._EOS) & (level > 0), level - 1, level)

    def allowed_mask(self) -> torch.Tensor:
        """(B, V) bool: the tokens each sequence may take next (all, unconstrained)."""
        b = self.phase.shape[0]
        if not self.constrained:
            return torch.ones((b, self._V), dtype=torch.bool, device=self.phase.device)
        coord, e1, e2, eos, bos = self._allowed_kinds()
        mask = torch.zeros((b, self._V), dtype=torch.bool, device=self.phase.device)
        mask[:, : self._n] = coord[:, None]
        mask[:, self._E1] = e1
        mask[:, self._E2] = e2
        mask[:, self._EOS] = eos
        mask[:, self._BOS] = bos
        mask[:, self._PAD] = self.phase == _DONE
        return mask

    def _fits(self, tokens: torch.Tensor) -> torch.Tensor:
        """Whether completions of ``tokens`` tokens in all fit the length budget."""
        if self.max_length is None:
            return torch.ones_like(tokens, dtype=torch.bool)
        return tokens <= self.max_length

    def _allowed_kinds(self):
        """(coordinate, E1, E2, EOS, BOS) allowed next, each (B,) bool."""
        p, coord = self.phase, self.coord
        after_e2, segment = p == _AFTER_E2, p == _SEGMENT
        # opening a new level: one more joint, three coordinates, an E1 per parent, E2, EOS
        more = self._fits(self.position + 3 + self.parents + 2)
        # inside a segment, at a joint boundary: E1 still to write, this one included
        left = self.parents - self.closed
        child = self._fits(self.position + 3 + left + 2)
        boundary = segment & (coord == 0)
        coord_ok = (p == _ROOT) | (after_e2 & more) | (segment & (coord > 0)) | (boundary & child)
        e1_ok = (after_e2 & more & (self.parents > 1)) | (
            boundary & ((left > 1) | (self.members > 0))
        )
        e2_ok = (p == _ROOT_E2) | (p == _LEVEL_E2)
        return coord_ok, e1_ok, e2_ok, after_e2, p == _START

    # ------------------------------------------------------------------ transitions
    def feed(self, tokens: torch.Tensor) -> torch.Tensor:
        """Consume one token per sequence.

        Parameters
        ----------
        tokens : (B,) int64 tensor
            Allowed tokens (from :meth:`allowed_mask`; ``PAD`` after ``EOS``). Not checked.

        Returns
        -------
        (B,) int64 tensor
            The level id of each token (:meth:`level_of`).
        """
        tokens = tokens.to(self.phase.device, torch.long)
        levels = self.level_of(tokens)
        s = self._state
        live = ~self.done
        if self._E2 is not None:
            s["e2_seen"] = s["e2_seen"] + ((tokens == self._E2) & live)
        if self.constrained:
            self._step(tokens)
        s["ended"] = s["ended"] | (tokens == self._EOS).long()
        return levels

    def _step(self, t: torch.Tensor) -> None:
        s = self._state
        p = s["phase"]
        live = p != _DONE
        s["position"] = s["position"] + live
        phase = torch.where(p == _START, _ROOT, p)

        # the root's coordinates
        root = p == _ROOT
        coord = torch.where(root, s["coord"] + 1, s["coord"])
        root_done = root & (coord == 3)
        coord = torch.where(root_done, 0, coord)
        n_joints = torch.where(root_done, 1, s["n_joints"])
        members = torch.where(root_done, 1, s["members"])
        phase = torch.where(root_done, _ROOT_E2, phase)

        # E2 closing a level: its joints become the next level's parents
        closing = (p == _ROOT_E2) | (p == _LEVEL_E2)
        parents = torch.where(closing, members, s["parents"])
        members = torch.where(closing, 0, members)
        phase = torch.where(closing, _AFTER_E2, phase)

        # after E2: EOS ends the sequence, anything else opens the next level's segment
        after = p == _AFTER_E2
        phase = torch.where(after & (t == self._EOS), _DONE, phase)
        opening = after & (t != self._EOS)
        level = torch.where(opening, s["level"] + 1, s["level"])
        closed = torch.where(opening, 0, s["closed"])

        # a segment step: E1 closes a parent's children, a coordinate extends a joint
        seg = opening | (p == _SEGMENT)
        e1 = seg & (t == self._E1)
        closed = torch.where(e1, closed + 1, closed)
        phase = torch.where(
            e1 & (closed == parents), _LEVEL_E2, torch.where(opening, _SEGMENT, phase)
        )
        coordinate = seg & (t != self._E1)
        coord = torch.where(coordinate, coord + 1, coord)
        joint = coordinate & (coord == 3)
        coord = torch.where(joint, 0, coord)
        n_joints = torch.where(joint, n_joints + 1, n_joints)
        members = torch.where(joint, members + 1, members)

        s.update(
            phase=phase,
            coord=coord,
            level=level,
            parents=parents,
            closed=closed,
            members=members,
            n_joints=n_joints,
        )


def block_parents(tokens: torch.Tensor, bits: int) -> tuple[torch.Tensor, torch.Tensor]:
    """Which joint's children the token after each position belongs to, and its bins.

    In an Auto-Connect stream the blocks of children come in the order their parents were
    written (the root's block, then those of level 1's joints, …), and every block but the
    deepest level's ends with ``E1``. So after position ``t`` the next token writes (or
    closes) the children of joint ``k_t = #E1 in tokens[:t+1]``, once the root's level is
    closed (``E2`` seen). After the deepest level's ``E2`` that joint is the first of the
    deepest level, whose children the model declines by writing ``EOS``.

    Parameters
    ----------
    tokens : (B, T) long tensor
        Auto-Connect ids at ``bits`` bits (``BOS`` first; ``PAD`` after ``EOS`` is ignored).
    bits : int

    Returns
    -------
    bins : (B, T, 3) long tensor
        The quantized (x, y, z) of joint ``k_t`` (0 where there is none).
    known : (B, T) bool tensor
        Whether position ``t`` has such a joint: the root's level is closed and joint
        ``k_t`` has all three coordinates in ``tokens[:t+1]`` (``False`` in the root's
        level and, for a malformed stream, wherever ``k_t`` is not yet written).

    Examples
    --------
    >>> import torch
    >>> from autoconnect_lite.tokenizer import AutoConnectTokenizer
    >>> tok = AutoConnectTokenizer(bits=7)
    >>> E1, E2 = tok.E1, tok.E2
    >>> seq = torch.tensor([[tok.BOS, 1, 2, 3, E2, 4, 5, 6, E1, E2, tok.EOS]])
    >>> bins, known = block_parents(seq, 7)
    >>> known[0].tolist()
    [False, False, False, False, True, True, True, True, True, True, True]
    >>> bins[0, 7].tolist(), bins[0, 9].tolist()
    ([1, 2, 3], [4, 5, 6])
    """
    layout = AutoConnectTokenizer(bits)  # the vocabulary layout's one home
    e1, e2 = layout.E1, layout.E2
    b, t = tokens.shape
    coordinate = tokens < layout.n_bins
    rank = coordinate.long().cumsum(1)  # coordinates up to and including t
    # every joint's bins, in the order written: (B, J, 3)
    joints = torch.zeros((b, t // 3 + 1, 3), dtype=torch.long, device=tokens.device)
    row, col = coordinate.nonzero(as_tuple=True)
    slot = rank[row, col] - 1  # the coordinate's place among all written
    joints[row, slot // 3, slot % 3] = tokens[row, col]
    parent = (tokens == e1).long().cumsum(1)
    known = ((tokens == e2).long().cumsum(1) > 0) & (rank >= 3 * (parent + 1))
    parent = parent.clamp(max=joints.shape[1] - 1)
    bins = joints.gather(1, parent[..., None].expand(b, t, 3))
    return bins * known[..., None], known


__all__ = ["BatchedGrammar", "block_parents"]
