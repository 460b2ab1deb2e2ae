"""Compiled search kernels (numba, cached on disk): A*, Dijkstra, JPS, Theta* and D* Lite.

Every kernel works on a grid padded with one ring of blocked cells and flattened row-major, so
a neighbour is ``u + offset`` with no bounds check, and the open list holds plain ints. The
per-query arrays are reused between queries with *generation stamps*: ``seen[v] == gen`` says
that ``g[v]`` and ``parent[v]`` belong to this query and ``closed[v] == gen`` that ``v`` is
closed, so nothing is cleared. The open list of A*, JPS and Theta* is a lazy binary heap of
``(f, g, node)`` in parallel arrays, ordered by ``f`` with ties toward larger ``g`` (the entry
nearer the goal); D* Lite, which removes and re-keys vertices, has an indexed heap.

Sources: Hart, Nilsson and Raphael 1968 (A*); Harabor and Grastien, "Online Graph Pruning for
Pathfinding on Grid Maps", AAAI 2011, and "The JPS Pathfinding System", SoCS 2012 (jump point
search, with the no-corner-cutting rules of the latter); Nash, Daniel, Koenig and Felner,
"Theta*: Any-Angle Path Planning on Grids", AAAI 2007; Koenig and Likhachev, "D* Lite", AAAI
2002 (figure 3, the optimised version). The kernels only search; the Python wrappers in
``_fast.py``, ``_anyangle.py`` and ``_dstarlite.py`` validate inputs and build the Path.

The searches (and the JPS+ table) are compiled ``nogil=True``: they touch only the arrays they
are given, so while one runs, ground control's event loop (or a second planning thread) runs
Python on the other core. Each search writes to its caller's per-query arrays (a
``_fast.Scratch`` taken from a pool, one query at a time), never to arrays another query may
hold. The short kernels (``check_path``, ``trace``, ``fill_segments``: microseconds over a
path) keep the GIL: a thread that lets it go must take it back, and when another thread is
busy in Python that wait is up to the interpreter's switch interval (5 ms), far more than
they run.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

SQRT2 = math.sqrt(2.0)
H_NONE, H_OCTILE, H_CHEBYSHEV, H_MANHATTAN, H_EUCLID = 0, 1, 2, 3, 4
INF = math.inf


# -- the open list: a binary heap of (f, g, node) held in three parallel arrays ----------------
# Lazy: a node whose g improves is pushed again and the stale entry is skipped when it surfaces.
# The keys sit next to each other in the heap arrays (no indirection through node arrays); the
# arrays double when full. Order: smaller f first, then larger g (the entry nearer the goal).


@njit(cache=True)
def _lgrow(hf, hg, hn):  # type: ignore[no-untyped-def]
    """The heap arrays at twice the size (copied in a loop: a slice copy would compile numba's
    shape-mismatch error message, string formatting and all, into the first call)."""
    n = hf.shape[0]
    nf = np.empty(2 * n, dtype=np.float64)
    ng = np.empty(2 * n, dtype=np.float64)
    nn = np.empty(2 * n, dtype=np.int64)
    for i in range(n):
        nf[i] = hf[i]
        ng[i] = hg[i]
        nn[i] = hn[i]
    return nf, ng, nn


@njit(cache=True, inline="always")
def _lpush(hf, hg, hn, n, f, g, v):  # type: ignore[no-untyped-def]
    if n == hf.shape[0]:
        hf, hg, hn = _lgrow(hf, hg, hn)
    _lput(hf, hg, hn, n, f, g, v)
    return hf, hg, hn


@njit(cache=True, inline="always")
def _lput(hf, hg, hn, n, f, g, v):  # type: ignore[no-untyped-def]
    """Add an entry to a heap of ``n`` entries that has room for it."""
    i = n
    while i > 0:
        p = (i - 1) >> 1
        if hf[p] < f or (hf[p] == f and hg[p] >= g):
            break
        hf[i] = hf[p]
        hg[i] = hg[p]
        hn[i] = hn[p]
        i = p
    hf[i] = f
    hg[i] = g
    hn[i] = v


@njit(cache=True, inline="always")
def _lsift_down(hf, hg, hn, i, n):  # type: ignore[no-untyped-def]
    lf, lg, ln = hf[i], hg[i], hn[i]
    while True:
        c = 2 * i + 1
        if c >= n:
            break
        if c + 1 < n and (hf[c + 1] < hf[c] or (hf[c + 1] == hf[c] and hg[c + 1] > hg[c])):
            c += 1
        if lf < hf[c] or (lf == hf[c] and lg >= hg[c]):
            break
        hf[i] = hf[c]
        hg[i] = hg[c]
        hn[i] = hn[c]
        i = c
    hf[i] = lf
    hg[i] = lg
    hn[i] = ln


@njit(cache=True, inline="always")
def _lpop(hf, hg, hn, n):  # type: ignore[no-untyped-def]
    """Remove the top of a heap of ``n`` entries; returns its node and g."""
    v = hn[0]
    gv = hg[0]
    n -= 1
    if n > 0:
        hf[0] = hf[n]
        hg[0] = hg[n]
        hn[0] = hn[n]
        _lsift_down(hf, hg, hn, 0, n)
    return v, gv


@njit(cache=True)
def _h(mode, vx, vy, tx, ty):  # type: ignore[no-untyped-def]
    dx = abs(vx - tx)
    dy = abs(vy - ty)
    if mode == H_OCTILE:
        if dx > dy:
            return dx + (SQRT2 - 1.0) * dy
        return dy + (SQRT2 - 1.0) * dx
    if mode == H_CHEBYSHEV:
        return float(dx if dx > dy else dy)
    if mode == H_MANHATTAN:
        return float(dx + dy)
    if mode == H_EUCLID:
        return math.sqrt(float(dx * dx + dy * dy))
    return 0.0


@njit(cache=True, inline="always")
def _many_h(mode, v, W, txs, tys, live):  # type: ignore[no-untyped-def]
    """The heuristic toward the nearest target not yet settled (0 when none is left)."""
    return _many_hxy(mode, v % W, v // W, txs, tys, live)


@njit(cache=True)
def _many_hxy(mode, vx, vy, txs, tys, live):  # type: ignore[no-untyped-def]
    if txs.shape[0] == 1:
        return _h(mode, vx, vy, txs[0], tys[0])
    best = INF
    for i in range(txs.shape[0]):
        if live[i]:
            h = _h(mode, vx, vy, txs[i], tys[i])
            if h < best:
                best = h
    return 0.0 if best == INF else best


@njit(cache=True, inline="always")
def _settle(u, targets, live):  # type: ignore[no-untyped-def]
    """Mark every copy of target ``u`` settled; returns how many were live."""
    hit = 0
    for i in range(targets.shape[0]):
        if live[i] and targets[i] == u:
            live[i] = 0
            hit += 1
    return hit


@njit(cache=True)
def _target_xy(targets, W):  # type: ignore[no-untyped-def]
    """Every target live (1), and its padded coordinates."""
    n_t = targets.shape[0]
    live = np.empty(n_t, dtype=np.int64)
    txs = np.empty(n_t, dtype=np.int64)
    tys = np.empty(n_t, dtype=np.int64)
    for i in range(n_t):
        live[i] = 1
        txs[i] = targets[i] % W
        tys[i] = targets[i] // W
    return live, txs, tys


@njit(cache=True)
def _rekey(hf, hg, hn, n, closed, gen, mode, W, txs, tys, live):  # type: ignore[no-untyped-def]
    """Aim the open list at the targets left: drop closed entries, new f, heapify."""
    m = 0
    for i in range(n):
        v = hn[i]
        if closed[v] != gen:
            hn[m] = v
            hg[m] = hg[i]
            hf[m] = hg[i] + _many_h(mode, v, W, txs, tys, live)
            m += 1
    for i in range(m // 2 - 1, -1, -1):
        _lsift_down(hf, hg, hn, i, m)
    return m


# -- A* / Dijkstra toward one or many targets -----------------------------------------------


@njit(cache=True, nogil=True)
def astar_kernel(  # type: ignore[no-untyped-def]
    blocked, enter, weighted, reverse, W, s, targets, goalmark, off, ox, oy, base, nmoves, cut,
    hmode, g, seen, closed, parent, gen,
):  # fmt: skip
    """A* from ``s`` until every target is settled; returns ``(settled, expanded)``.

    With several targets the heuristic is the minimum over those not yet settled, consistent as
    a minimum of consistent heuristics; when one is settled the open list is re-keyed, so every
    node still leaves it with its optimal ``g`` (the closed ones already had theirs). A node
    is closed iff ``closed[v] == gen``; ``goalmark`` flags the target cells. ``reverse``
    charges the cell a move *leaves* toward ``s``, so the tree holds each target's path to
    ``s``.
    """
    n_t = targets.shape[0]
    live, txs, tys = _target_xy(targets, W)
    remaining = n_t
    hf = np.empty(1024, dtype=np.float64)
    hg = np.empty(1024, dtype=np.float64)
    hn = np.empty(1024, dtype=np.int64)
    seen[s] = gen
    g[s] = 0.0
    parent[s] = s
    hf[0], hg[0], hn[0] = (
        _many_h(hmode, s, W, txs, tys, live),
        0.0,
        s,
    )  # the first entry: no push to compile
    n = 1
    expanded = 0
    while n > 0:
        u, gu = _lpop(hf, hg, hn, n)
        n -= 1
        if closed[u] == gen or gu > g[u]:
            continue
        closed[u] = gen
        expanded += 1
        if goalmark[u]:
            remaining -= _settle(u, targets, live)
            if remaining == 0:
                break
            if hmode != H_NONE:
                n = _rekey(hf, hg, hn, n, closed, gen, hmode, W, txs, tys, live)
        for k in range(nmoves):
            v = u + off[k]
            if blocked[v]:
                continue
            if k >= 4 and not cut and (blocked[u + ox[k]] or blocked[u + oy[k]]):
                continue
            ng = gu + base[k] * (enter[u] if reverse else enter[v]) if weighted else gu + base[k]
            if closed[v] == gen or (seen[v] == gen and ng >= g[v]):
                continue
            seen[v] = gen
            g[v] = ng
            parent[v] = u
            hf, hg, hn = _lpush(hf, hg, hn, n, ng + _many_h(hmode, v, W, txs, tys, live), ng, v)
            n += 1
    return n_t - remaining, expanded


@njit(cache=True, inline="always")
def trace(parent, s, t):  # type: ignore[no-untyped-def]
    """The node ids from ``s`` to ``t`` along ``parent`` pointers.

    Parents that never reach ``s`` (a cycle: arrays another query wrote to) give the chain cut
    at one entry per cell, which the caller's check rejects, rather than a loop that holds the
    GIL for ever.
    """
    n = 1
    v = t
    while v != s and n <= parent.shape[0]:
        v = parent[v]
        n += 1
    out = np.empty(n, dtype=np.int64)
    v = t
    for i in range(n - 1, -1, -1):
        out[i] = v
        v = parent[v]
    return out


# -- jump point search ----------------------------------------------------------------------


@njit(cache=True, inline="always")
def _free(blocked, W, x, y):  # type: ignore[no-untyped-def]
    return not blocked[y * W + x]


@njit(cache=True)
def _scan(blocked, i, st, sd, goalmark, cut):  # type: ignore[no-untyped-def]
    """Walk from flat cell ``i`` by ``st``: the steps to the first jump point, or -1 at a wall.

    ``sd`` is the unit step across the direction of travel (``W`` when moving along x, 1 along
    y), so both sides are checked with the same two tests. Steps, not the cell, are returned
    so that the caller gets the jump point's coordinates without an integer division.
    """
    k = 0
    if cut:
        # Harabor and Grastien 2011: a blocked side cell forces the diagonal past it.
        while True:
            i += st
            k += 1
            if blocked[i]:
                return -1
            if goalmark[i]:
                return k
            if (not blocked[i + st + sd] and blocked[i + sd]) or (
                not blocked[i + st - sd] and blocked[i - sd]
            ):
                return k
    # SoCS 2012, no corner cutting: a side cell that opens up after a wall is forced.
    while True:
        i += st
        k += 1
        if blocked[i]:
            return -1
        if goalmark[i]:
            return k
        if (not blocked[i + sd] and blocked[i + sd - st]) or (
            not blocked[i - sd] and blocked[i - sd - st]
        ):
            return k


@njit(cache=True, inline="always")
def _jump(blocked, W, i, dx, dy, goalmark, cut, level):  # type: ignore[no-untyped-def]
    """The steps from flat cell ``i`` in direction (dx, dy) to the next jump point, or -1.

    A diagonal walk also stops after ``level`` steps (-1: never), where it comes level with
    the goal's row or column while heading toward it: Rabin's "target jump point" of JPS+,
    kept here too so that JPS and JPS+ expand the same jump points and return the same path.
    """
    sx = dx
    sy = dy * W
    if dx == 0 or dy == 0:
        # One call site, with run-time ints: every distinct call (a literal 1 for ``sd``, say)
        # would be a specialisation of its own for numba to compile on the first query.
        st, sd = (sx, W) if dy == 0 else (sy, sx * sx + 1)
        return _scan(blocked, i, st, sd, goalmark, cut)
    one = sx * sx  # 1, as a run-time int (see above)
    k = 0
    while True:
        if not cut and (blocked[i + sx] or blocked[i + sy]):
            return -1
        i += sx + sy
        k += 1
        if blocked[i]:
            return -1
        if goalmark[i] or k == level:
            return k
        if cut and (
            (not blocked[i - sx + sy] and blocked[i - sx])
            or (not blocked[i + sx - sy] and blocked[i - sy])
        ):
            return k
        if _scan(blocked, i, sx, W, goalmark, cut) >= 0:
            return k
        if _scan(blocked, i, sy, one, goalmark, cut) >= 0:
            return k


@njit(cache=True, inline="always")
def _successor_dirs(blocked, W, x, y, dx, dy, cut, out):  # type: ignore[no-untyped-def]
    """The pruned directions out of a jump point entered moving (dx, dy); returns how many.

    Direction k is ``(out[2 k], out[2 k + 1])``.
    """
    n = 0
    if dx == 0 and dy == 0:
        # Ranges, not tuples: iterating a tuple compiles an iterator of its own.
        for ddx in range(-1, 2):
            for ddy in range(-1, 2):
                if ddx != 0 or ddy != 0:
                    out[2 * n] = ddx
                    out[2 * n + 1] = ddy
                    n += 1
        return n
    if dx != 0 and dy != 0:
        out[0], out[1] = dx, 0
        out[2], out[3] = 0, dy
        out[4], out[5] = dx, dy
        n = 3
        if cut:
            if not _free(blocked, W, x - dx, y):
                out[2 * n], out[2 * n + 1] = -dx, dy
                n += 1
            if not _free(blocked, W, x, y - dy):
                out[2 * n], out[2 * n + 1] = dx, -dy
                n += 1
        return n
    out[0], out[1] = dx, dy
    n = 1
    if dx != 0:
        for side in range(1, -2, -2):
            if cut:
                if not _free(blocked, W, x, y + side):
                    out[2 * n], out[2 * n + 1] = dx, side
                    n += 1
            elif _free(blocked, W, x, y + side) and not _free(blocked, W, x - dx, y + side):
                out[2 * n], out[2 * n + 1] = 0, side
                out[2 * n + 2], out[2 * n + 3] = dx, side
                n += 2
    else:
        for side in range(1, -2, -2):
            if cut:
                if not _free(blocked, W, x + side, y):
                    out[2 * n], out[2 * n + 1] = side, dy
                    n += 1
            elif _free(blocked, W, x + side, y) and not _free(blocked, W, x + side, y - dy):
                out[2 * n], out[2 * n + 1] = side, 0
                out[2 * n + 2], out[2 * n + 3] = side, dy
                n += 2
    return n


@njit(cache=True, inline="always")
def _jump_points(blocked, W, u, p, cut, goalmark, tx, ty, dirs, js, cs):  # type: ignore[no-untyped-def]
    """The jump points out of ``u`` entered from ``p``, into ``js`` with their step costs in
    ``cs`` (the same costs as jps_plus_kernel, bit for bit, so ties break alike); returns how
    many. A jump also stops on a ``goalmark`` cell, and a diagonal one level with the target
    (tx, ty) while heading toward it (Rabin's target jump point; tx < 0: none)."""
    ux, uy = u % W, u // W
    px, py = p % W, p // W
    dx = 1 if ux > px else (-1 if ux < px else 0)
    dy = 1 if uy > py else (-1 if uy < py else 0)
    nd = _successor_dirs(blocked, W, ux, uy, dx, dy, cut, dirs)
    m = 0
    for k in range(nd):
        ddx, ddy = dirs[2 * k], dirs[2 * k + 1]
        level = -1
        if tx >= 0 and ddx != 0 and ddy != 0:
            gx, gy = tx - ux, ty - uy
            if gx * ddx > 0 and gy * ddy > 0:
                level = abs(gx) if abs(gx) < abs(gy) else abs(gy)
        steps = _jump(blocked, W, u, ddx, ddy, goalmark, cut, level)
        if steps >= 0:
            js[m] = u + steps * (ddx + ddy * W)
            cs[m] = SQRT2 * steps if ddx != 0 and ddy != 0 else float(steps)
            m += 1
    return m


@njit(cache=True, nogil=True)
def jps_many_kernel(  # type: ignore[no-untyped-def]
    blocked, W, s, targets, goalmark, cut, g, seen, closed, parent, gen
):
    """Jump point search from ``s`` on a uniform grid until every target is settled.

    The open list and the re-keying toward several targets are those of :func:`astar_kernel`;
    a jump also stops on any target cell. Returns ``(settled, expanded)``. With one target
    it expands what :func:`jps_kernel` expands, in the same order.
    """
    n_t = targets.shape[0]
    live, txs, tys = _target_xy(targets, W)
    remaining = n_t
    dirs = np.empty(16, dtype=np.int64)
    js = np.empty(8, dtype=np.int64)
    cs = np.empty(8, dtype=np.float64)
    hf = np.empty(1024, dtype=np.float64)
    hg = np.empty(1024, dtype=np.float64)
    hn = np.empty(1024, dtype=np.int64)
    seen[s] = gen
    g[s] = 0.0
    parent[s] = s
    hf[0], hg[0], hn[0] = (
        _many_h(H_OCTILE, s, W, txs, tys, live),
        0.0,
        s,
    )  # the first entry: no push to compile
    n = 1
    expanded = 0
    while n > 0:
        u, gu = _lpop(hf, hg, hn, n)
        n -= 1
        if closed[u] == gen or gu > g[u]:
            continue
        closed[u] = gen
        expanded += 1
        if goalmark[u]:
            remaining -= _settle(u, targets, live)
            if remaining == 0:
                break
            n = _rekey(hf, hg, hn, n, closed, gen, H_OCTILE, W, txs, tys, live)
        one = n_t == 1
        m = _jump_points(blocked, W, u, parent[u], cut, goalmark, txs[0] if one else -1,
                         tys[0] if one else -1, dirs, js, cs)  # fmt: skip
        for k in range(m):
            j = js[k]
            if closed[j] == gen:
                continue
            ng = gu + cs[k]
            if seen[j] == gen and ng >= g[j]:
                continue
            seen[j] = gen
            g[j] = ng
            parent[j] = u
            jx, jy = j % W, j // W
            if one:
                hj = _h(H_OCTILE, jx, jy, txs[0], tys[0])
            else:
                hj = _many_hxy(H_OCTILE, jx, jy, txs, tys, live)
            hf, hg, hn = _lpush(hf, hg, hn, n, ng + hj, ng, j)
            n += 1
    return n_t - remaining, expanded


# -- jump point search to one goal: the default planner's first query -------------------------
# One compiled function and nothing it calls: no numba dispatcher of its own for a helper (each
# is compiled apart, with its own Python entry point and LLVM module), no array allocated in
# compiled code (np.empty compiles its overload on the first call). The caller owns the open
# list, the direction buffer and the path buffer; when one is full the kernel returns, the
# caller grows it and calls again, and the search resumes where it stopped.

JPS_DONE, JPS_FOUND, JPS_HEAP_FULL, JPS_PATH_FULL = 0, 1, 2, 3


@njit(cache=True, inline="always")
def _trace_into(parent, s, t, W, out, n, expanded):  # type: ignore[no-untyped-def]
    """The end of :func:`jps_kernel` and :func:`jps_plus_kernel` once ``t`` is closed: the
    path's cells into ``out`` and ``(JPS_FOUND, n, expanded, m)``, or ``JPS_PATH_FULL``."""
    # Count the cells along the parents, then fill them in from the goal back.
    m = 1
    v = t
    while v != s:
        p = parent[v]
        ax = abs(v % W - p % W)
        ay = abs(v // W - p // W)
        m += ax if ax > ay else ay
        v = p
    if m > out.shape[0]:
        return JPS_PATH_FULL, n, expanded, m
    i = m - 1
    out[i] = t
    v = t
    while v != s:
        p = parent[v]
        ddx = p % W - v % W
        ddy = p // W - v // W
        step = (1 if ddx > 0 else (-1 if ddx < 0 else 0)) + W * (
            1 if ddy > 0 else (-1 if ddy < 0 else 0)
        )
        while v != p:
            v += step
            i -= 1
            out[i] = v
    return JPS_FOUND, n, expanded, m


@njit(cache=True, nogil=True, error_model="numpy")
def jps_kernel(  # type: ignore[no-untyped-def]
    blocked, W, s, t, cut, g, stamp, parent, gen, hf, hg, hn, n, expanded, dirs, out
):
    """Jump point search from ``s`` to ``t`` on a uniform grid, and the path's cells.

    The caller starts the search (``s`` open with g 0 and the only heap entry, ``n = 1``,
    ``expanded = 0``). Returns ``(status, n, expanded, m)``: ``JPS_FOUND`` with the path's
    ``m`` cells in ``out[:m]``, ``JPS_DONE`` when ``t`` cannot be reached, ``JPS_HEAP_FULL``
    when the open list may not have room for a node's successors (grow ``hf``, ``hg``, ``hn``
    and call again with the returned ``n`` and ``expanded``), ``JPS_PATH_FULL`` when ``out``
    is shorter than the path's ``m`` cells (give a longer one and call again).

    One stamp array marks a node open in this query (``stamp[v] == 2 gen``) or closed
    (``2 gen + 1``): every page of the search arrays of a 4096 x 4096 grid is faulted in on
    its first query, and a second array (seen and closed) cost 64 MiB of that.

    The open list, the pruning, the jumps and the step costs are those of
    :func:`jps_many_kernel` with one target (so the two, and :func:`jps_plus_kernel`, expand
    the same jump points in the same order), written out in this one body: every helper
    inlined by numba is compiled again at each call site, and one that is not is a compiled
    function of its own. ``error_model="numpy"``: no zero-division checks (``W`` > 2) to
    compile.
    """
    tx, ty = t % W, t // W
    opened, shut = 2 * gen, 2 * gen + 1
    found = stamp[t] == shut
    while not found and n > 0:
        if n + 8 > hf.shape[0]:
            return JPS_HEAP_FULL, n, expanded, 0
        # Pop the top (_lpop, _lsift_down).
        u = hn[0]
        gu = hg[0]
        n -= 1
        if n > 0:
            lf, lg, ln = hf[n], hg[n], hn[n]
            i = 0
            while True:
                c = 2 * i + 1
                if c >= n:
                    break
                if c + 1 < n and (hf[c + 1] < hf[c] or (hf[c + 1] == hf[c] and hg[c + 1] > hg[c])):
                    c += 1
                if lf < hf[c] or (lf == hf[c] and lg >= hg[c]):
                    break
                hf[i] = hf[c]
                hg[i] = hg[c]
                hn[i] = hn[c]
                i = c
            hf[i] = lf
            hg[i] = lg
            hn[i] = ln
        if stamp[u] == shut or gu > g[u]:
            continue
        stamp[u] = shut
        expanded += 1
        if u == t:
            found = True
            break
        ux, uy = u % W, u // W
        p = parent[u]
        px, py = p % W, p // W
        dx = 1 if ux > px else (-1 if ux < px else 0)
        dy = 1 if uy > py else (-1 if uy < py else 0)
        # The pruned directions (_successor_dirs).
        nd = 0
        if dx == 0 and dy == 0:
            for ddx in range(-1, 2):
                for ddy in range(-1, 2):
                    if ddx != 0 or ddy != 0:
                        dirs[2 * nd] = ddx
                        dirs[2 * nd + 1] = ddy
                        nd += 1
        elif dx != 0 and dy != 0:
            dirs[0], dirs[1] = dx, 0
            dirs[2], dirs[3] = 0, dy
            dirs[4], dirs[5] = dx, dy
            nd = 3
            if cut:
                if blocked[u - dx]:
                    dirs[2 * nd], dirs[2 * nd + 1] = -dx, dy
                    nd += 1
                if blocked[u - dy * W]:
                    dirs[2 * nd], dirs[2 * nd + 1] = dx, -dy
                    nd += 1
        else:
            dirs[0], dirs[1] = dx, dy
            nd = 1
            for side in range(1, -2, -2):
                # The cell beside u, and the one beside its predecessor on the move.
                beside = u + side * W if dx != 0 else u + side
                behind = beside - dx - dy * W
                if cut:
                    if blocked[beside]:
                        dirs[2 * nd] = dx if dx != 0 else side
                        dirs[2 * nd + 1] = side if dx != 0 else dy
                        nd += 1
                elif not blocked[beside] and blocked[behind]:
                    dirs[2 * nd] = 0 if dx != 0 else side
                    dirs[2 * nd + 1] = side if dx != 0 else 0
                    dirs[2 * nd + 2] = dx if dx != 0 else side
                    dirs[2 * nd + 3] = side if dx != 0 else dy
                    nd += 2
        for k in range(nd):
            ddx, ddy = dirs[2 * k], dirs[2 * k + 1]
            diag = ddx != 0 and ddy != 0
            level = -1
            if diag:
                gx, gy = tx - ux, ty - uy
                if gx * ddx > 0 and gy * ddy > 0:
                    level = abs(gx) if abs(gx) < abs(gy) else abs(gy)
            # The jump (_jump, _scan); steps stays -1 at a wall.
            sx = ddx
            sy = ddy * W
            i = u
            kk = 0
            steps = -1
            while True:
                if diag:
                    if not cut and (blocked[i + sx] or blocked[i + sy]):
                        break
                    i += sx + sy
                    kk += 1
                    if blocked[i]:
                        break
                    if (
                        i == t
                        or kk == level
                        or (
                            cut
                            and (
                                (not blocked[i - sx + sy] and blocked[i - sx])
                                or (not blocked[i + sx - sy] and blocked[i - sy])
                            )
                        )
                    ):
                        steps = kk
                        break
                # The side scans from a diagonal step (along x, then y), or the straight move.
                for a in range(2 if diag else 1):
                    if diag:
                        st = sx if a == 0 else sy
                        sd = W if a == 0 else 1
                    else:
                        st = sx + sy
                        sd = W if ddy == 0 else 1
                    # A side cell is forced where a free cell follows a blocked one, one
                    # step apart along st: cells j + sd, j + sd + st when corners may be cut
                    # (2011), j + sd - st, j + sd without (2012); one test for the two rules.
                    lead = st if cut else 0
                    j = i
                    sc = 0
                    while True:
                        j += st
                        sc += 1
                        if blocked[j]:
                            break
                        a1 = j + lead + sd
                        a2 = j + lead - sd
                        forced = (not blocked[a1] and blocked[a1 - st]) or (
                            not blocked[a2] and blocked[a2 - st]
                        )
                        if j == t or forced:
                            steps = kk if diag else sc
                            break
                    if steps >= 0:
                        break
                if steps >= 0 or not diag:
                    break
            if steps < 0:
                continue
            jp = u + steps * (ddx + ddy * W)
            if stamp[jp] == shut:
                continue
            ng = gu + (SQRT2 * steps if diag else float(steps))
            if stamp[jp] == opened and ng >= g[jp]:
                continue
            stamp[jp] = opened
            g[jp] = ng
            parent[jp] = u
            hx = abs(ux + ddx * steps - tx)
            hy = abs(uy + ddy * steps - ty)
            fj = ng + (hx + (SQRT2 - 1.0) * hy if hx > hy else hy + (SQRT2 - 1.0) * hx)
            # Push (_lput).
            i = n
            while i > 0:
                q = (i - 1) >> 1
                if hf[q] < fj or (hf[q] == fj and hg[q] >= ng):
                    break
                hf[i] = hf[q]
                hg[i] = hg[q]
                hn[i] = hn[q]
                i = q
            hf[i] = fj
            hg[i] = ng
            hn[i] = jp
            n += 1
    if not found:
        return JPS_DONE, n, expanded, 0
    return _trace_into(parent, s, t, W, out, n, expanded)


@njit(cache=True, inline="always")
def fill_segments(points, W):  # type: ignore[no-untyped-def]
    """Jump points -> every cell between them (each segment is straight or diagonal)."""
    n = 1
    for i in range(points.shape[0] - 1):
        a, b = points[i], points[i + 1]
        ddx = abs(b % W - a % W)
        ddy = abs(b // W - a // W)
        n += ddx if ddx > ddy else ddy
    out = np.empty(n, dtype=np.int64)
    out[0] = points[0]
    k = 1
    for i in range(points.shape[0] - 1):
        a, b = points[i], points[i + 1]
        ddx = b % W - a % W
        ddy = b // W - a // W
        sx = 1 if ddx > 0 else (-1 if ddx < 0 else 0)
        sy = 1 if ddy > 0 else (-1 if ddy < 0 else 0)
        steps = ddx * sx if ddx * sx > ddy * sy else ddy * sy
        for _ in range(steps):
            a += sx + sy * W
            out[k] = a
            k += 1
    return out


# -- validation of a move-by-move path ------------------------------------------------------


@njit(cache=True, error_model="numpy")
def check_path(blocked, enter, weighted, W, cells, conn8, cut, diag_cost):  # type: ignore[no-untyped-def]
    """``(bad_step, cost)``: ``bad_step`` is -1 when every move is legal, else the first bad one."""
    if blocked[cells[0]]:
        return 0, INF
    total = 0.0
    for i in range(1, cells.shape[0]):
        a, b = cells[i - 1], cells[i]
        ddx = b % W - a % W
        ddy = b // W - a // W
        if blocked[b] or ddx < -1 or ddx > 1 or ddy < -1 or ddy > 1 or (ddx == 0 and ddy == 0):
            return i, INF
        if ddx != 0 and ddy != 0:
            if not conn8:
                return i, INF
            if not cut and (blocked[a + ddx] or blocked[a + ddy * W]):
                return i, INF
            step = diag_cost
        else:
            step = 1.0
        total += step * enter[b] if weighted else step
    return -1, total


# -- Theta* ---------------------------------------------------------------------------------


@njit(cache=True)
def line_of_sight(blocked, W, a, b, cut):  # type: ignore[no-untyped-def]
    """True when the segment between the centres of cells ``a`` and ``b`` touches no obstacle.

    The segment's supercover is walked: every cell its interior crosses must be free, and where
    it passes exactly through a cell corner, the two cells beside the corner must be free too
    unless corners may be cut (the same rule as a diagonal move).
    """
    x, y = a % W, a // W
    x1, y1 = b % W, b // W
    nx, ny = abs(x1 - x), abs(y1 - y)
    sx = 1 if x1 > x else -1
    sy = 1 if y1 > y else -1
    ix = 0
    iy = 0
    if blocked[a]:
        return False
    while ix < nx or iy < ny:
        dec = (1 + 2 * ix) * ny - (1 + 2 * iy) * nx
        if dec == 0:
            if not cut and (blocked[y * W + x + sx] or blocked[(y + sy) * W + x]):
                return False
            x += sx
            y += sy
            ix += 1
            iy += 1
        elif dec < 0:
            x += sx
            ix += 1
        else:
            y += sy
            iy += 1
        if blocked[y * W + x]:
            return False
    return True


@njit(cache=True, inline="always")
def _euclid(W, a, b):  # type: ignore[no-untyped-def]
    dx = float(a % W - b % W)
    dy = float(a // W - b // W)
    return math.sqrt(dx * dx + dy * dy)


@njit(cache=True, nogil=True)
def theta_kernel(  # type: ignore[no-untyped-def]
    blocked, W, s, t, off, ox, oy, nmoves, cut, g, seen, closed, parent, gen
):
    """Theta* (Nash et al. 2007): "path 2" through the parent when it is in sight."""
    tx, ty = t % W, t // W
    hf = np.empty(1024, dtype=np.float64)
    hg = np.empty(1024, dtype=np.float64)
    hn = np.empty(1024, dtype=np.int64)
    seen[s] = gen
    g[s] = 0.0
    parent[s] = s
    hf[0], hg[0], hn[0] = (
        _h(H_EUCLID, s % W, s // W, tx, ty),
        0.0,
        s,
    )  # the first entry: no push to compile
    n = 1
    expanded = 0
    while n > 0:
        u, gu = _lpop(hf, hg, hn, n)
        n -= 1
        if closed[u] == gen or gu > g[u]:
            continue
        closed[u] = gen
        expanded += 1
        if u == t:
            return True, expanded
        pu = parent[u]
        for k in range(nmoves):
            v = u + off[k]
            if blocked[v] or closed[v] == gen:
                continue
            if k >= 4 and not cut and (blocked[u + ox[k]] or blocked[u + oy[k]]):
                continue
            src = pu if pu != u and line_of_sight(blocked, W, pu, v, cut) else u
            ng = g[src] + _euclid(W, src, v)
            if seen[v] == gen and ng >= g[v]:
                continue
            seen[v] = gen
            g[v] = ng
            parent[v] = src
            hf, hg, hn = _lpush(hf, hg, hn, n, ng + _h(H_EUCLID, v % W, v // W, tx, ty), ng, v)
            n += 1
    return False, expanded


# -- D* Lite --------------------------------------------------------------------------------
# Koenig and Likhachev 2002, fig. 3. The search runs from the goal back to the start: g(s) is
# the cost from s to the goal, rhs(s) the one-step lookahead min over successors s' of
# c(s, s') + g(s'). The key is [k1; k2] = [min(g, rhs) + h(s_start, s) + km; min(g, rhs)],
# kept in ``k1`` and ``k2``; the heap orders by k1 then k2 (smaller first).
#
# The heuristic is scaled by H_SCALE < 1. Exact arithmetic would make the key of a vertex on
# a straight run from the start equal to the start's key; in floating point the octile sum and
# the path's sum of steps round differently, the vertex's key can land a hair above the start's,
# and an underconsistent vertex is then left in the queue while the start looks settled (a
# stale, too-small cost). A scaled consistent heuristic is still consistent and the slack it
# leaves (1e-9 relative) is far above the rounding (1e-16 relative per step).
H_SCALE = 1.0 - 1e-9


@njit(cache=True, inline="always")
def _kless(a, b, k1, k2):  # type: ignore[no-untyped-def]
    return k1[a] < k1[b] or (k1[a] == k1[b] and k2[a] < k2[b])


@njit(cache=True)
def _ksift_up(heap, pos, k1, k2, i):  # type: ignore[no-untyped-def]
    v = heap[i]
    while i > 0:
        p = (i - 1) >> 1
        w = heap[p]
        if not _kless(v, w, k1, k2):
            break
        heap[i] = w
        pos[w] = i
        i = p
    heap[i] = v
    pos[v] = i


@njit(cache=True)
def _ksift_down(heap, pos, k1, k2, i, size):  # type: ignore[no-untyped-def]
    v = heap[i]
    while True:
        c = 2 * i + 1
        if c >= size:
            break
        if c + 1 < size and _kless(heap[c + 1], heap[c], k1, k2):
            c += 1
        w = heap[c]
        if not _kless(w, v, k1, k2):
            break
        heap[i] = w
        pos[w] = i
        i = c
    heap[i] = v
    pos[v] = i


@njit(cache=True)
def _kremove(heap, pos, k1, k2, size, v):  # type: ignore[no-untyped-def]
    i = pos[v]
    size[0] -= 1
    n = size[0]
    pos[v] = -1
    if i == n:
        return
    w = heap[n]
    heap[i] = w
    pos[w] = i
    _ksift_up(heap, pos, k1, k2, i)
    _ksift_down(heap, pos, k1, k2, pos[w], n)


@njit(cache=True)
def _kset(heap, pos, k1, k2, size, v, a, b):  # type: ignore[no-untyped-def]
    """U.Insert or U.Update: give ``v`` the key [a; b]."""
    k1[v] = a
    k2[v] = b
    if pos[v] < 0:
        n = size[0]
        heap[n] = v
        size[0] = n + 1
        _ksift_up(heap, pos, k1, k2, n)
    else:
        _ksift_up(heap, pos, k1, k2, pos[v])
        _ksift_down(heap, pos, k1, k2, pos[v], size[0])


@njit(cache=True, inline="always")
def _cost(blocked, enter, W, u, k, off, ox, oy, base, cut):  # type: ignore[no-untyped-def]
    """c(u, u + off[k]): inf when the move is not allowed."""
    return _move_cost(blocked, enter, True, u, k, off, ox, oy, base, cut)


@njit(cache=True, inline="always")
def _move_cost(blocked, enter, weighted, u, k, off, ox, oy, base, cut):  # type: ignore[no-untyped-def]
    """:func:`_cost`, reading ``enter`` only when ``weighted`` (all 1 otherwise)."""
    v = u + off[k]
    if blocked[u] or blocked[v]:
        return INF
    if k >= 4 and not cut and (blocked[u + ox[k]] or blocked[u + oy[k]]):
        return INF
    return base[k] * enter[v] if weighted else base[k]


@njit(cache=True)
def dstar_rhs(blocked, enter, W, u, off, ox, oy, base, nmoves, cut, g):  # type: ignore[no-untyped-def]
    """min over successors s' of c(u, s') + g(s')."""
    best = INF
    for k in range(nmoves):
        c = _cost(blocked, enter, W, u, k, off, ox, oy, base, cut)
        if c < INF:
            x = c + g[u + off[k]]
            if x < best:
                best = x
    return best


@njit(cache=True)
def dstar_update_vertex(  # type: ignore[no-untyped-def]
    u, g, rhs, heap, pos, k1, k2, size, s_start, km, hmode, W
):
    if g[u] != rhs[u]:
        m = min(g[u], rhs[u])
        h = H_SCALE * _h(hmode, s_start % W, s_start // W, u % W, u // W)
        _kset(heap, pos, k1, k2, size, u, m + h + km, m)
    elif pos[u] >= 0:
        _kremove(heap, pos, k1, k2, size, u)


@njit(cache=True, nogil=True)
def dstar_compute_shortest_path(  # type: ignore[no-untyped-def]
    blocked, enter, W, off, ox, oy, base, nmoves, cut, hmode,
    g, rhs, heap, pos, k1, k2, size, s_start, s_goal, km,
):  # fmt: skip
    """ComputeShortestPath(); returns the number of vertices expanded."""
    expanded = 0
    sx, sy = s_start % W, s_start // W
    while size[0] > 0:
        u = heap[0]
        ms = min(g[s_start], rhs[s_start])
        start_k1 = ms + km  # h(s_start, s_start) = 0
        top_less = k1[u] < start_k1 or (k1[u] == start_k1 and k2[u] < ms)
        # rhs != g rather than the paper's rhs > g: the start ends consistent, so g(s_start)
        # and rhs(s_start) both hold its cost when the loop stops.
        if not (top_less or rhs[s_start] != g[s_start]):
            break
        expanded += 1
        k_old1, k_old2 = k1[u], k2[u]
        m = min(g[u], rhs[u])
        k_new1 = m + H_SCALE * _h(hmode, sx, sy, u % W, u // W) + km
        k_new2 = m
        if k_old1 < k_new1 or (k_old1 == k_new1 and k_old2 < k_new2):
            _kset(heap, pos, k1, k2, size, u, k_new1, k_new2)
        elif g[u] > rhs[u]:
            g[u] = rhs[u]
            _kremove(heap, pos, k1, k2, size, u)
            for k in range(nmoves):
                s = u - off[k]  # a predecessor: s + off[k] == u
                if s == s_goal or blocked[s]:
                    continue
                c = _cost(blocked, enter, W, s, k, off, ox, oy, base, cut)
                # UpdateVertex only where rhs fell: elsewhere g and rhs are as they were, and
                # every inconsistent vertex is already queued (most of a first search's calls).
                if c < INF and c + g[u] < rhs[s]:
                    rhs[s] = c + g[u]
                    dstar_update_vertex(s, g, rhs, heap, pos, k1, k2, size, s_start, km, hmode, W)
        else:
            g_old = g[u]
            g[u] = INF
            for k in range(nmoves + 1):
                if k == nmoves:
                    s = u
                    c = INF
                else:
                    s = u - off[k]
                    if blocked[s]:
                        continue
                    c = _cost(blocked, enter, W, s, k, off, ox, oy, base, cut)
                recomputed = s != s_goal and (s == u or rhs[s] == c + g_old)
                if recomputed:
                    rhs[s] = dstar_rhs(blocked, enter, W, s, off, ox, oy, base, nmoves, cut, g)
                # As above: a vertex whose rhs was not recomputed kept its g and rhs.
                if recomputed or s == u:
                    dstar_update_vertex(s, g, rhs, heap, pos, k1, k2, size, s_start, km, hmode, W)
    return expanded


@njit(cache=True, inline="always")
def _append(out, n, v):  # type: ignore[no-untyped-def]
    """``out`` with ``v`` put at ``n``, in twice the room when it was full."""
    if n == out.shape[0]:
        grown = np.empty(2 * n, dtype=np.int64)
        grown[:n] = out
        out = grown
    out[n] = v
    return out


@njit(cache=True)
def dstar_path(blocked, enter, W, s_start, s_goal, off, ox, oy, base, nmoves, cut, g):  # type: ignore[no-untyped-def]
    """Follow argmin c(s, s') + g(s') from the start; an empty array if the walk gets stuck."""
    out = np.empty(16, dtype=np.int64)
    out[0] = s_start
    n = 1
    s = s_start
    limit = blocked.shape[0]
    while s != s_goal:
        best = INF
        nxt = -1
        for k in range(nmoves):
            c = _cost(blocked, enter, W, s, k, off, ox, oy, base, cut)
            if c < INF:
                x = c + g[s + off[k]]
                if x < best:
                    best = x
                    nxt = s + off[k]
        if nxt < 0 or n > limit:
            return out[:0]
        out = _append(out, n, nxt)
        n += 1
        s = nxt
    return out[:n]


# -- reusing a search's cost-to-goal after cells became dearer -------------------------------
# After a fresh D* Lite search (a backward A* from the goal toward s0 with heuristic
# hb(v) = H_SCALE * h(s0, v), stopped at the start's cost C*), the field
#   F(v) = g(v)                                   where v was expanded (its exact cost-to-goal),
#   F(v) = max(H_SCALE * h(v, goal), C* - hb(v))  elsewhere
# is a consistent lower bound of the cost-to-goal: an unexpanded vertex had a key of at least
# C* (its cost-to-goal plus hb is at least C*, A*'s own bound), and across the boundary the
# queue's keys give the consistency. Cells made dearer keep a lower bound consistent, so an A*
# from wherever the vehicle is now, guided by F, is exact. A vertex is *intact* when a chain of
# moves that each still cost the fall in g leads from it to the goal: its F is then exact, so
# the search stops at the first one it closes (Hernandez, Meseguer, Sun and Koenig, "Tree
# Adaptive A*", AAMAS 2011, reuse earlier searches' paths to the goal the same way; Koenig and
# Likhachev, "Adaptive A*", AAMAS 2005, for the consistency of such a heuristic). Intact ones
# are marked ``2 gen`` in ``mark``: the last path given, past its last broken move, and each
# closed vertex one such move from a marked one. On a uniform 8-connected grid the search is
# JPS instead (``reuse_jps``), its jumps stopping on the intact part of the last path.


@njit(cache=True, inline="always")
def _field(v, g, hmode, W, s0x, s0y, tx, ty, cstar):  # type: ignore[no-untyped-def]
    if g[v] < INF:
        return g[v]
    a = H_SCALE * _h(hmode, v % W, v // W, tx, ty)
    b = cstar - H_SCALE * _h(hmode, s0x, s0y, v % W, v // W)
    return a if a > b else b


@njit(cache=True)
def _seed_suffix(blocked, enter, weighted, seed, t, off, ox, oy, base, nmoves, cut, g):  # type: ignore[no-untyped-def]
    """Where the intact part of ``seed`` (the last path given) begins: the first index from
    which each of its moves still costs the fall in ``g``; ``-1`` when it does not end at
    ``t``."""
    n = seed.shape[0]
    if n == 0 or seed[n - 1] != t:
        return -1
    for i in range(n - 2, -1, -1):
        a, b = seed[i], seed[i + 1]
        if g[a] == INF:
            return i + 1
        c = INF
        for k in range(nmoves):
            if a + off[k] == b:
                c = _move_cost(blocked, enter, weighted, a, k, off, ox, oy, base, cut)
                break
        if c == INF or c + g[b] > g[a]:
            return i + 1
    return 0


@njit(cache=True)
def _intact_tail(blocked, enter, weighted, u, t, off, ox, oy, base, nmoves, cut, g, mark, gen):  # type: ignore[no-untyped-def]
    """The way from an intact ``u`` to ``t``: from each vertex a move that still costs the
    fall in ``g`` onto one marked intact (each but ``t`` has one: that is how it was marked)."""
    out = np.empty(64, dtype=np.int64)
    out[0] = u
    n = 1
    s = u
    while s != t:
        nxt = -1
        for k in range(nmoves):
            c = _move_cost(blocked, enter, weighted, s, k, off, ox, oy, base, cut)
            v = s + off[k]
            if c < INF and mark[v] == 2 * gen and c + g[v] <= g[s]:
                nxt = v
                break
        if nxt < 0 or n > blocked.shape[0]:
            return out[:0]
        out = _append(out, n, nxt)
        n += 1
        s = nxt
    return out[:n]


@njit(cache=True, nogil=True)
def reuse_search(  # type: ignore[no-untyped-def]
    blocked, enter, weighted, W, off, ox, oy, base, nmoves, cut, hmode, gfield, s0, cstar, s, t,
    seed, g, seen, closed, parent, mark, gen,
):  # fmt: skip
    """A* from ``s`` guided by the field above; returns ``(v, expanded, tail)``: ``v`` the
    first closed vertex known intact (the path is the tree's way to it, then ``tail`` from it
    to the goal), or ``-1`` when the goal cannot be reached. The field is never below the
    octile heuristic, so this expands no more than a plain A* would."""
    hf = np.empty(1024, dtype=np.float64)
    hg = np.empty(1024, dtype=np.float64)
    hn = np.empty(1024, dtype=np.int64)
    s0x, s0y, tx, ty = s0 % W, s0 // W, t % W, t // W
    mark[t] = 2 * gen
    first = _seed_suffix(blocked, enter, weighted, seed, t, off, ox, oy, base, nmoves, cut, gfield)
    for i in range(max(first, 0), seed.shape[0]):
        mark[seed[i]] = 2 * gen
    seen[s] = gen
    g[s] = 0.0
    parent[s] = s
    hf[0], hg[0], hn[0] = _field(s, gfield, hmode, W, s0x, s0y, tx, ty, cstar), 0.0, s
    n = 1
    expanded = 0
    while n > 0:
        u, gu = _lpop(hf, hg, hn, n)
        n -= 1
        if closed[u] == gen or gu > g[u]:
            continue
        closed[u] = gen
        expanded += 1
        # Intact: marked, or (looked for in the moves the expansion takes anyway) one move
        # that still costs the fall in F from a marked vertex. A vertex not known intact is
        # expanded, which is always sound; its descent is not followed to the goal (descents
        # run side by side without meeting: following each costs more than the search does).
        fu = gfield[u]
        intact = fu < INF and mark[u] == 2 * gen
        for k in range(nmoves):
            if intact:
                break
            c = _move_cost(blocked, enter, weighted, u, k, off, ox, oy, base, cut)
            if c == INF:
                continue
            v = u + off[k]
            if fu < INF and mark[v] == 2 * gen and c + gfield[v] <= fu:
                mark[u] = 2 * gen
                intact = True
                break
            ng = gu + c
            if closed[v] == gen or (seen[v] == gen and ng >= g[v]):
                continue
            f = ng + _field(v, gfield, hmode, W, s0x, s0y, tx, ty, cstar)
            if f == INF:  # no way to the goal from v before the change, nor after it
                continue
            seen[v] = gen
            g[v] = ng
            parent[v] = u
            hf, hg, hn = _lpush(hf, hg, hn, n, f, ng, v)
            n += 1
        if intact:
            tail = _intact_tail(blocked, enter, weighted, u, t, off, ox, oy, base, nmoves, cut,
                                gfield, mark, gen)  # fmt: skip
            return u, expanded, tail
    return -1, expanded, np.empty(0, dtype=np.int64)


@njit(cache=True, nogil=True)
def reuse_jps(  # type: ignore[no-untyped-def]
    blocked, enter, W, off, ox, oy, base, nmoves, cut, gfield, s0, cstar, s, t, seed,
    g, seen, closed, parent, goalmark, gen,
):  # fmt: skip
    """:func:`reuse_search` as jump point search, for a uniform 8-connected grid and the
    octile metric: the jumps of :func:`jps_many_kernel`, the field above as heuristic, and
    the intact part of ``seed`` with ``t`` as the targets a jump stops on. Returns ``(points,
    expanded, rest)``: the jump points from ``s`` to the first target closed (empty when the
    goal cannot be reached), then ``rest``, the part of ``seed`` after it (empty when it is
    ``t``). ``goalmark`` is left as it was found (zeros)."""
    first = _seed_suffix(blocked, enter, False, seed, t, off, ox, oy, base, nmoves, cut, gfield)
    first = seed.shape[0] if first < 0 else first
    for i in range(first, seed.shape[0]):
        goalmark[seed[i]] = 1
    goalmark[t] = 1
    s0x, s0y, tx, ty = s0 % W, s0 // W, t % W, t // W
    dirs = np.empty(16, dtype=np.int64)
    js = np.empty(8, dtype=np.int64)
    cs = np.empty(8, dtype=np.float64)
    hf = np.empty(1024, dtype=np.float64)
    hg = np.empty(1024, dtype=np.float64)
    hn = np.empty(1024, dtype=np.int64)
    seen[s] = gen
    g[s] = 0.0
    parent[s] = s
    hf[0], hg[0], hn[0] = _field(s, gfield, H_OCTILE, W, s0x, s0y, tx, ty, cstar), 0.0, s
    n = 1
    expanded = 0
    found = -1
    while n > 0:
        u, gu = _lpop(hf, hg, hn, n)
        n -= 1
        if closed[u] == gen or gu > g[u]:
            continue
        closed[u] = gen
        expanded += 1
        if goalmark[u]:
            found = u
            break
        m = _jump_points(blocked, W, u, parent[u], cut, goalmark, -1, -1, dirs, js, cs)
        for k in range(m):
            j = js[k]
            if closed[j] == gen:
                continue
            ng = gu + cs[k]
            if seen[j] == gen and ng >= g[j]:
                continue
            f = ng + _field(j, gfield, H_OCTILE, W, s0x, s0y, tx, ty, cstar)
            if f == INF:
                continue
            seen[j] = gen
            g[j] = ng
            parent[j] = u
            hf, hg, hn = _lpush(hf, hg, hn, n, f, ng, j)
            n += 1
    for i in range(first, seed.shape[0]):
        goalmark[seed[i]] = 0
    goalmark[t] = 0
    if found < 0:
        return np.empty(0, dtype=np.int64), expanded, np.empty(0, dtype=np.int64)
    rest = np.empty(0, dtype=np.int64)
    for i in range(first, seed.shape[0] - 1):
        if seed[i] == found:
            rest = seed[i + 1 :].copy()
            break
    return trace(parent, s, found), expanded, rest


# -- JPS+ -----------------------------------------------------------------------------------
# Rabin, "JPS+: An Extreme A* Speed Optimization for Static Uniform Cost Grids", Game AI Pro
# 2, 2015 (the no-corner-cutting rules). For every cell and each of the 8 directions the table
# holds how far a jump goes: > 0, the distance to the jump point the scan of jps_kernel would
# stop at; <= 0, minus the number of free steps before a wall. A query reads the table
# instead of scanning, and stops short on the goal's row, column or diagonal ("target jump
# points"). Directions are indexed as ``DIRS``.

DIRS = ((1, 0), (0, 1), (-1, 0), (0, -1), (1, 1), (-1, 1), (-1, -1), (1, -1))
# The index in DIRS of (dx, dy), at (dy + 1) * 3 + dx + 1.
DIR_INDEX = (6, 3, 7, 2, -1, 0, 5, 1, 4)


@njit(cache=True, inline="always")
def _forced(blocked, v, st, sd):  # type: ignore[no-untyped-def]
    return (not blocked[v + sd] and blocked[v + sd - st]) or (
        not blocked[v - sd] and blocked[v - sd - st]
    )


@njit(cache=True, nogil=True)
def jps_plus_table(blocked, W, H):  # type: ignore[no-untyped-def]
    """The jump distances of every cell in the 8 directions (``int32[W * H, 8]``: a cell's
    eight in one cache line, which is what an expansion reads)."""
    n = W * H
    dist = np.zeros((n, 8), dtype=np.int32)
    # Straight directions: sweep against the direction of travel, so u + st is done first.
    for d in range(4):
        dx, dy = DIRS[d]
        st = dx + dy * W
        sd = W if dy == 0 else 1
        for yy in range(1, H - 1):
            y = H - 1 - yy if dy > 0 else yy
            for xx in range(1, W - 1):
                x = W - 1 - xx if dx > 0 else xx
                u = y * W + x
                v = u + st
                if blocked[v]:
                    dist[u, d] = 0
                elif _forced(blocked, v, st, sd):
                    dist[u, d] = 1
                elif dist[v, d] > 0:
                    dist[u, d] = dist[v, d] + 1
                else:
                    dist[u, d] = dist[v, d] - 1
    for d in range(4, 8):
        dx, dy = DIRS[d]
        sx, sy = dx, dy * W
        cx = 0 if dx > 0 else 2  # the straight directions along x and along y
        cy = 1 if dy > 0 else 3
        for yy in range(1, H - 1):
            y = H - 1 - yy if dy > 0 else yy
            for xx in range(1, W - 1):
                x = W - 1 - xx if dx > 0 else xx
                u = y * W + x
                v = u + sx + sy
                if blocked[u + sx] or blocked[u + sy] or blocked[v]:
                    dist[u, d] = 0
                elif dist[v, cx] > 0 or dist[v, cy] > 0:
                    dist[u, d] = 1
                elif dist[v, d] > 0:
                    dist[u, d] = dist[v, d] + 1
                else:
                    dist[u, d] = dist[v, d] - 1
    return dist


@njit(cache=True, nogil=True, error_model="numpy")
def jps_plus_kernel(  # type: ignore[no-untyped-def]
    blocked, dist, W, s, t, g, stamp, parent, gen, hf, hg, hn, n, expanded, dirs, out
):
    """JPS+ from ``s`` to ``t`` (no corner cutting), and the path's cells.

    Called, and returning, as :func:`jps_kernel` (the caller owns the open list and buffers;
    ``JPS_HEAP_FULL`` and ``JPS_PATH_FULL`` resume), and it expands the same jump points in
    the same order: only the jumps are read from ``dist`` instead of scanned. Written out in
    one body for the same reason as :func:`jps_kernel`.
    """
    tx, ty = t % W, t // W
    opened, shut = 2 * gen, 2 * gen + 1
    found = stamp[t] == shut
    while not found and n > 0:
        if n + 8 > hf.shape[0]:
            return JPS_HEAP_FULL, n, expanded, 0
        # Pop the top (_lpop, _lsift_down).
        u = hn[0]
        gu = hg[0]
        n -= 1
        if n > 0:
            lf, lg, ln = hf[n], hg[n], hn[n]
            i = 0
            while True:
                c = 2 * i + 1
                if c >= n:
                    break
                if c + 1 < n and (hf[c + 1] < hf[c] or (hf[c + 1] == hf[c] and hg[c + 1] > hg[c])):
                    c += 1
                if lf < hf[c] or (lf == hf[c] and lg >= hg[c]):
                    break
                hf[i] = hf[c]
                hg[i] = hg[c]
                hn[i] = hn[c]
                i = c
            hf[i] = lf
            hg[i] = lg
            hn[i] = ln
        if stamp[u] == shut or gu > g[u]:
            continue
        stamp[u] = shut
        expanded += 1
        if u == t:
            found = True
            break
        ux, uy = u % W, u // W
        p = parent[u]
        px, py = p % W, p // W
        pdx = 1 if ux > px else (-1 if ux < px else 0)
        pdy = 1 if uy > py else (-1 if uy < py else 0)
        # The pruned directions (_successor_dirs, no corner cutting).
        nd = 0
        if pdx == 0 and pdy == 0:
            for ddx in range(-1, 2):
                for ddy in range(-1, 2):
                    if ddx != 0 or ddy != 0:
                        dirs[2 * nd] = ddx
                        dirs[2 * nd + 1] = ddy
                        nd += 1
        elif pdx != 0 and pdy != 0:
            dirs[0], dirs[1] = pdx, 0
            dirs[2], dirs[3] = 0, pdy
            dirs[4], dirs[5] = pdx, pdy
            nd = 3
        else:
            dirs[0], dirs[1] = pdx, pdy
            nd = 1
            for side in range(1, -2, -2):
                beside = u + side * W if pdx != 0 else u + side
                if not blocked[beside] and blocked[beside - pdx - pdy * W]:
                    dirs[2 * nd] = 0 if pdx != 0 else side
                    dirs[2 * nd + 1] = side if pdx != 0 else 0
                    dirs[2 * nd + 2] = pdx if pdx != 0 else side
                    dirs[2 * nd + 3] = side if pdx != 0 else pdy
                    nd += 2
        gx, gy = tx - ux, ty - uy
        for k in range(nd):
            dx, dy = dirs[2 * k], dirs[2 * k + 1]
            jd = dist[u, DIR_INDEX[(dy + 1) * 3 + dx + 1]]
            reach = abs(jd)
            steps = 0
            if dx == 0 or dy == 0:
                along = gx * dx + gy * dy  # signed distance to the goal along the move
                across = gy if dy == 0 else gx
                if across == 0 and 0 < along <= reach:
                    steps = along
                elif jd > 0:
                    steps = jd
                else:
                    continue
                step_cost = float(steps)
            else:
                m = abs(gx) if abs(gx) < abs(gy) else abs(gy)
                if gx * dx > 0 and gy * dy > 0 and m <= reach:
                    steps = m
                elif jd > 0:
                    steps = jd
                else:
                    continue
                step_cost = SQRT2 * steps
            j = u + steps * (dx + dy * W)
            if stamp[j] == shut:
                continue
            ng = gu + step_cost
            if stamp[j] == opened and ng >= g[j]:
                continue
            stamp[j] = opened
            g[j] = ng
            parent[j] = u
            hx = abs(ux + dx * steps - tx)
            hy = abs(uy + dy * steps - ty)
            fj = ng + (hx + (SQRT2 - 1.0) * hy if hx > hy else hy + (SQRT2 - 1.0) * hx)
            # Push (_lput).
            i = n
            while i > 0:
                q = (i - 1) >> 1
                if hf[q] < fj or (hf[q] == fj and hg[q] >= ng):
                    break
                hf[i] = hf[q]
                hg[i] = hg[q]
                hn[i] = hn[q]
                i = q
            hf[i] = fj
            hg[i] = ng
            hn[i] = j
            n += 1
    if not found:
        return JPS_DONE, n, expanded, 0
    return _trace_into(parent, s, t, W, out, n, expanded)
