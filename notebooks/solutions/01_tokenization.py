"""Solutions of lesson 01's exercises (01_tokenization.ipynb), one function per exercise.

Reveal one in the notebook with ``%load -s my_encode solutions/01_tokenization.py``.
"""

from autoconnect_lite.skeleton import quantize


def my_encode(skeleton, tok):
    """BOS, the root's xyz, E2; then level by level: each parent's children and E1, then E2;
    the deepest level's joints get no E1; EOS."""
    q = quantize(skeleton.joints)  # (J, 3) bins at 7 bits
    out = [tok.BOS, *q[skeleton.root], tok.E2]
    level = [skeleton.root]
    while any(skeleton.children[j] for j in level):
        below = []
        for j in level:
            for c in skeleton.children[j]:
                out.extend(q[c])
                below.append(c)
            out.append(tok.E1)
        out.append(tok.E2)
        level = below
    return [int(t) for t in out] + [tok.EOS]


def my_decode_parents(tokens, tok):
    """Parents of the joints in order of appearance: a pointer walks over the previous
    level's joints, moving on at every E1; E2 makes the level just read the parents."""
    parents = [-1]
    coords = 0  # coordinate tokens read (three per joint)
    previous, current = [0], []  # joints of the level above, joints of this level
    k = 0  # which joint of the previous level is the current parent
    for t in tokens[5:]:  # after BOS x y z E2
        if t < tok.n_bins:
            coords += 1
            if coords % 3 == 0:
                current.append(len(parents))
                parents.append(previous[k])
        elif t == tok.E1:
            k += 1
        elif t == tok.E2:
            previous, current, k = current, [], 0
        elif t == tok.EOS:
            break
    return parents


def my_level_ids(tokens, tok):
    """A token's level is the number of E2 before it; EOS one less; after EOS 0."""
    out, seen_e2, ended = [], 0, False
    for t in tokens:
        if ended:
            out.append(0)
        elif t == tok.EOS:
            out.append(seen_e2 - 1)
            ended = True
        else:
            out.append(seen_e2)
            seen_e2 += t == tok.E2
    return out
