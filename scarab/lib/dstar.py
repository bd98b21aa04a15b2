"""D* Lite on the mesh's grid: the state the planner keeps, its first search, its repairs.

The state covers one region (a rectangle of squares with a blocked border, row-major,
width W) for one goal.  Costs are integers: a straight step is SU = 2^20 units, a
diagonal DU = √2·SU rounded, entering a square next to a blocked one costs ``pen`` more.
Integers make equal costs exactly equal.  (Rounding √2 to 2^-20 cannot change which path
is cheapest unless two paths differ in more than about 900 diagonal steps.)

The search runs backward, from the goal, so that g (the cost to the goal) stays valid
when the robot moves (Koenig and Likhachev's D* Lite; km shifts the keys as the start
moves).  ``fresh`` is its first search, written as a tight A*; ``Plan.replan`` repairs
it after squares change class and the robot moves (``change``, ``move``, ``compute``);
``extract`` reads the path.

Heap entries are single ints, (k1, class, square) packed so that int order is their
order: k1 = min(g, rhs) + h + km, h the octile distance to the start; at equal k1, first
the squares whose g is too low (class 0: g < rhs; forgetting them first, nothing at their
level is settled on a value about to be withdrawn), then by index.  (Which square of a
tie comes first changes neither what is settled nor the path: see below.  Ordering ties
by h as well took a field of 44 bits, and keys twice as long cost a fresh search 3 to 4 %.)
The packing is additive, key = ((m + h + km) << A) + class·CL + square, so that in a
fresh search a predecessor's key is its successor's plus a constant of the step and of
the successor's *kind*: h is linear inside each octant around the start, so how it
changes along the 8 steps from a square takes one of 28 forms (``kinds``), and every
square but the start has one (``Layout.kinds``, ``Layout.by_kind``).

Which path, and why the state tells it.  Of the cheapest paths, the planner returns the
one whose every step goes to the first neighbour in the order of DIRS that begins a
cheapest path; it depends on the graph only.  Write g* for the true cost to the goal,
F = g*(start), m = min(g, rhs).  The state keeps: rhs is the one-step lookahead (the
least cost(s, v) + g(v)) and bp gives it; every square with g != rhs has an entry whose
k1 is at most its own (a key only grows as km grows, and when m falls an entry is
pushed).  A search stops only when the start is consistent and every entry's k1 is above
F + km: the whole tie band (the squares with g* + h = F) is settled.  (Stopping at the
start would leave band squares unknown, and which of the equally cheap paths they begin
would depend on how the state was reached: see docs/library.md.)  Then:
(B) a consistent u with g(u) + h(u) <= F has g(u) >= g*(u): else follow bp from u; each
    next square has m smaller by the step and still below its g*, and h larger by at
    most the step (h is consistent), until a square with g < rhs, whose entry would have
    k1 <= F + km.
(A) a u with g*(u) + h(u) <= F is consistent with g(u) = g*(u): along a cheapest path
    from u every square has g* + h <= F; from the goal back, a square whose rhs is below
    g* would start a walk as in (B), and one with rhs = g* != g would have such an entry.
So a neighbour y of a path square x begins a cheapest path iff y is consistent and
g(y) = g(x) - cost(x, y), whatever searches and repairs made the state: ``extract`` tries
the neighbours in order.
"""
from __future__ import annotations

import functools
import math
from heapq import heapify, heappop, heappush, heappushpop
from itertools import chain, repeat

from .mesh import BLOCKED, FREE, NEAR

SU = 1 << 20                       # a straight step, in cost units
DU = round(math.sqrt(2) * SU)      # a diagonal step
SQRT2 = math.sqrt(2)
SHIFT = 22                         # bits that hold the square
MASK = (1 << SHIFT) - 1
A = SHIFT + 1                      # k1 starts here
M = 1 << A                         # h, counted in k1
CL = 1 << SHIFT                    # class 1: rhs <= g (overconsistent), or a fresh search's entry
MAX_CELLS = 1 << SHIFT             # the largest region a search may cover
BIG = 1 << 62                      # infinity
COMPACT = 4                        # the heap is rebuilt when longer than COMPACT x the squares
_NO_NEAR = bytes([FREE, FREE, BLOCKED]) + bytes(253)


def no_near(cls: bytearray) -> bytearray:
    """The classes with NEAR made FREE: without a penalty they cost the same."""
    return cls.translate(_NO_NEAR)


# the 8 directions; a direction's code is its index + 1 (0: none)
DIRS = ((1, 0), (0, 1), (-1, 0), (0, -1), (1, 1), (-1, 1), (-1, -1), (1, -1))
OPP = tuple(DIRS.index((-dx, -dy)) + 1 for dx, dy in DIRS)


def _cheb(ax: int, ay: int) -> int:
    return max(abs(ax), abs(ay))


def octile(dx: int, dy: int) -> int:
    """h: the cost of the cheapest path over (dx, dy) squares with nothing in the way."""
    dx, dy = abs(dx), abs(dy)
    return SU * (dx + dy) + (DU - 2 * SU) * min(dx, dy)


class Layout:
    """Per region width: neighbour offsets and the pruned tables, and each index's (x, y)."""

    _cache: dict = {}

    def __init__(self, W: int, H: int) -> None:
        off = [dx + dy * W for dx, dy in DIRS]
        base = [DU if dx and dy else SU for dx, dy in DIRS]
        # predecessors s = u + e of u, with the code of the step s -> u
        self.preds = tuple((off[k], base[k], OPP[k]) for k in range(8))
        # ... without those adjacent to u's successor p = u + DIRS[d - 1] (or p itself): going
        # straight to p is cheaper (the three squares form a triangle of sides 1, 1 and √2)
        keep = [[k for k, (ex, ey) in enumerate(DIRS)
                 if d == 0 or _cheb(ex - DIRS[d - 1][0], ey - DIRS[d - 1][1]) > 1] for d in range(9)]
        self.fresh = tuple(tuple((off[k], base[k], OPP[k]) for k in ks) for ks in keep)
        # the same, for each kind of square around the start (see kinds()), with each
        # predecessor's key less its successor's
        self.by_kind = tuple(
            tuple(tuple((off[k], base[k], OPP[k], (base[k] << A) + M * dh[k] + off[k]) for k in ks) for ks in keep)
            for dh in kinds())
        # successors v = s + e of s, with the step's code
        self.succs = tuple((off[k], base[k], k + 1) for k in range(8))
        self.cols = list(range(W)) * H
        self.rows = list(chain.from_iterable(repeat(y, W) for y in range(H)))
        self.W, self.H = W, H

    def kinds(self, sx: int, sy: int) -> bytes:
        """Each square's kind (the index into ``by_kind``) for a start at (sx, sy); START for
        the start.  A window of one pattern of the (dx, dy) plane: a slice per row."""
        W, H = self.W, self.H
        R, p = _pattern(max(W, H))
        pw = 2 * R - 1
        at = (R - 1 - sy) * pw + R - 1 - sx  # (dx, dy) = (-sx, -sy): the region's first square
        return b"".join([p[k:k + W] for k in range(at, at + H * pw, pw)])

    @classmethod
    def get(cls, W: int, H: int) -> "Layout":
        """The layout of a W x H region (a few are kept: regions repeat)."""
        lay = cls._cache.get((W, H))
        if lay is None:
            if len(cls._cache) > 8:
                cls._cache.clear()
            lay = cls._cache[(W, H)] = cls(W, H)
        return lay


START = 255                        # the start's kind (its neighbours' h is computed)


def _dhs(dx: int, dy: int) -> tuple:
    """How h changes along each step of DIRS from (dx, dy) around the start."""
    h = octile(dx, dy)
    return tuple(octile(dx + ex, dy + ey) - h for ex, ey in DIRS)


def _rep(dx: int, dy: int) -> tuple[int, int]:
    """A square near the start of the same kind as (dx, dy).  h is linear in each octant,
    so the 8 changes depend only on the signs of dx and dy, |dx| and |dy| up to 3 and
    their difference up to 3: beyond, no neighbour crosses an octant's border."""
    ax, ay = abs(dx), abs(dy)
    m = min(ax, ay)
    if m > 3:
        ax, ay = ax - m + 3, ay - m + 3
    if ax > ay + 3:
        ax = ay + 3
    elif ay > ax + 3:
        ay = ax + 3
    return (-ax if dx < 0 else ax), (-ay if dy < 0 else ay)


@functools.cache
def kinds() -> tuple:
    """Every kind of square there is around a start (28): its 8 changes of h, in order."""
    return tuple(sorted({_dhs(dx, dy) for dx in range(-6, 7) for dy in range(-6, 7) if dx or dy}))


@functools.cache
def _rep_kinds() -> dict:
    """The kind (its index in kinds()) of every representative _rep gives."""
    index = {dh: k for k, dh in enumerate(kinds())}
    return {(dx, dy): index[_dhs(dx, dy)] for dx in range(-6, 7) for dy in range(-6, 7) if dx or dy}


_PATTERN: tuple = (0, b"")


def _pattern(n: int) -> tuple:
    """(R, the kinds of (dx, dy) for |dx|, |dy| < R, row-major) with R >= n: kept, and
    grown when a larger region comes (doubled up to 1024, 4 MB; beyond, to the size
    asked, in multiples of 64).  Along a row the kind changes only at |dx| <= 3 and
    within 3 of |dy|: the runs between are written whole."""
    global _PATTERN
    R, p = _PATTERN
    if R >= n:
        return R, p
    R = -(-max(n, min(2 * R, 1024)) // 64) * 64
    reps, out = _rep_kinds(), []
    for dy in range(1 - R, R):
        a = abs(dy)
        at = 1 - R
        for d in sorted(set(range(-3, 4)) | {sg * (a + j) for j in range(-3, 4) for sg in (1, -1)}):
            if d < at or d >= R:
                continue
            if d > at:  # the run before this breakpoint
                out.append(bytes([reps[_rep(d - 1, dy)]]) * (d - at))
            out.append(bytes([START if d == dy == 0 else reps[_rep(d, dy)]]))
            at = d + 1
        if at < R:
            out.append(bytes([reps[_rep(R - 1, dy)]]) * (R - at))
    p = memoryview(b"".join(out))
    _PATTERN = R, p
    return R, p


class Plan:
    """A D* Lite state: costs to ``goal`` over one region of one mesh lineage.

    g and rhs are D* Lite's (cost-to-goal, and its one-step lookahead: rhs[s] is the least
    cost(s, v) + g[v] over the successors v); bp[s] is the code of a step that gives
    rhs[s]; heap holds an entry for every inconsistent square (g != rhs) whose k1 is at
    most the square's own, with stale entries besides.
    """

    __slots__ = ("i0", "j0", "W", "cls", "pen", "goal", "start", "start_real", "g", "rhs",
                 "bp", "heap", "km", "jpos", "lay", "work")

    def key(self, u: int) -> int:
        """u's heap entry: k1 = min(g, rhs) + h + km, its class, u; packed."""
        g, r = self.g[u], self.rhs[u]
        cols, rows, s = self.lay.cols, self.lay.rows, self.start
        h = octile(cols[u] - cols[s], rows[u] - rows[s])
        return (((r if r < g else g) + self.km) << A) + h * M + (CL if r < g else 0) + u

    def recompute(self, s: int) -> None:
        """rhs(s) = min over the successors v of cost(s, v) + g(v), with the argmin in bp."""
        if s == self.goal:
            return
        g, cls, pen = self.g, self.cls, self.pen
        best, code = BIG, 0
        if cls[s] != BLOCKED:
            for off, base, k in self.lay.succs:
                c = cls[s + off]
                if c != BLOCKED:
                    val = g[s + off] + base + (pen if c == NEAR else 0)
                    if val < best:
                        best, code = val, k
        self.rhs[s] = best
        self.bp[s] = code

    def change(self, n: int, new: int) -> None:
        """Square n's (effective) class is now ``new``: update the edges into and out of it."""
        cls, g, rhs, bp, heap = self.cls, self.g, self.rhs, self.bp, self.heap
        if cls[n] == new:
            return
        cls[n] = new
        enter = BIG if new == BLOCKED else g[n] + (self.pen if new == NEAR else 0)
        for off, base, k in self.lay.preds:
            s = n + off
            if cls[s] == BLOCKED or s == self.goal:
                continue
            via, r = enter + base, rhs[s]
            if via < r or (via == r and k < bp[s]):
                rhs[s], bp[s] = via, k
            elif bp[s] == k and via > r:
                self.recompute(s)
            if g[s] != rhs[s]:
                heappush(heap, self.key(s))
        self.recompute(n)
        if g[n] != rhs[n]:
            heappush(heap, self.key(n))

    def move(self, start: int) -> None:
        """The robot is now at ``start``: its square is usable even if blocked."""
        old = self.start
        if start == old:
            return
        lay = self.lay
        self.km += octile(lay.cols[start] - lay.cols[old], lay.rows[start] - lay.rows[old])
        self.start = start
        self.change(old, self.start_real)
        self.start_real = self.cls[start]
        if self.start_real == BLOCKED:
            self.change(start, NEAR)

    def replan(self, changes: list, start: int) -> bool:
        """Repair after squares changed class ([(index, class)]) and the robot moved to
        ``start``; False if the repair grew too large (then search afresh)."""
        for n, c in changes:
            if n == self.start:
                self.start_real = c
                c = NEAR if c == BLOCKED else c
            self.change(n, c)
        self.move(start)
        if not self.compute():
            return False
        if len(self.heap) > COMPACT * len(self.cls):  # many stale entries: keep the live ones
            g, rhs = self.g, self.rhs
            self.heap = [self.key(u) for u in {e & MASK for e in self.heap} if g[u] != rhs[u]]
            heapify(self.heap)
        return True

    def compute(self) -> bool:
        """D* Lite's repair: settle squares until the start's cost, and the tie band, are
        right: the start is consistent and every entry's k1 is above its own (the stop
        rule of the module's docstring).

        Returns False, leaving the state unusable, after ``work`` heap entries: a repair
        that large (a quarter of the squares a fresh search settled, each costing two to
        four times as much) would cost about as much as a fresh search.  (``recompute``
        is written out inline: this loop is a replan's time.)"""
        g, rhs, bp, cls, heap, pen, goal = self.g, self.rhs, self.bp, self.cls, self.heap, self.pen, self.goal
        lay = self.lay
        cols, rows, preds, succs = lay.cols, lay.rows, lay.preds, lay.succs
        s, km = self.start, self.km
        sx, sy = cols[s], rows[s]
        su, d, a, mm, cl, mask, big = SU, DU - 2 * SU, A, M, CL, MASK, BIG
        pop, push = heappop, heappush
        budget = self.work

        def key(u: int, m: int, c: int) -> int:  # self.key, given m = min(g, rhs) and the class c
            dx, dy = cols[u] - sx, rows[u] - sy
            if dx < 0:
                dx = -dx
            if dy < 0:
                dy = -dy
            return ((m + km) << a) + (su * (dx + dy) + d * (dx if dx < dy else dy)) * mm + c + u

        while heap:
            budget -= 1
            if budget < 0:
                return False
            gs = g[s]
            if gs == rhs[s] and heap[0] >= (gs + km + 1) << a:
                break  # the stop rule
            top = pop(heap)
            u = top & mask
            gu, ru = g[u], rhs[u]
            if gu == ru:
                continue  # consistent: a stale entry
            k = key(u, ru, cl) if ru < gu else key(u, gu, 0)
            if k != top:
                push(heap, k)  # its key changed since (km grew, rhs moved): requeue
                continue
            if ru < gu:  # overconsistent: settle it, offer it to its predecessors
                g[u] = ru
                enter = ru + pen if cls[u] == 1 else ru  # 1: NEAR
                todo = []
                for off, base, code in preds:
                    p = u + off
                    if cls[p] != 2 and p != goal:
                        via, r = enter + base, rhs[p]
                        if via < r:
                            rhs[p], bp[p] = via, code
                            todo.append(p)
                        elif via == r and code < bp[p]:
                            bp[p] = code
            else:  # underconsistent: forget it; those whose best step was into it look again
                g[u] = big
                todo = [u] if ru != big else []
                for off, base, code in preds:
                    p = u + off
                    if bp[p] == code and cls[p] != 2 and p != goal:
                        best, bc = big, 0
                        for off2, base2, code2 in succs:
                            v = p + off2
                            c = cls[v]
                            if c != 2:
                                val = g[v] + base2 + pen if c == 1 else g[v] + base2
                                if val < best:
                                    best, bc = val, code2
                        rhs[p], bp[p] = best, bc
                        if g[p] != best:
                            todo.append(p)
            for p in todo:
                gp, rp = g[p], rhs[p]
                push(heap, key(p, rp, cl) if rp < gp else key(p, gp, 0))
        return True


def fresh(plan: Plan) -> None:
    """The first search: A* backward from the goal, in the keys' order, leaving a D* Lite state.

    It stops after the start, once every entry left has a larger k1 (the tie band is
    settled; see the module's docstring).  A predecessor's key is u's plus a constant of
    the step and of u's kind, read from a table (``Layout.by_kind``); only the start's
    neighbours have h computed.  The smallest new key goes straight to the next pop
    (``heappushpop``): it is often the next square."""
    lay, cls = plan.lay, plan.cls
    N = len(cls)
    g = [BIG] * N
    rhs = [BIG] * N
    bp = bytearray(N)
    st = bytearray(cls)  # the class, until settled: then 2, as for blocked squares
    goal, s, pen = plan.goal, plan.start, plan.pen
    cols, rows, fresh, by_kind = lay.cols, lay.rows, lay.fresh, lay.by_kind
    sx, sy = cols[s], rows[s]
    kind = lay.kinds(sx, sy)
    a, cl, mask, penA = A, CL, MASK, pen << A
    heap: list = []
    pop, push, pushpop = heappop, heappush, heappushpop
    rhs[goal] = 0
    top = octile(cols[goal] - sx, rows[goal] - sy) * M + cl + goal  # the goal's entry
    stop = BIG << a
    while True:
        if top >= stop:  # the start is settled, and the tie band
            push(heap, top)
            break
        u = top & mask
        c = st[u]
        if c != 2:  # else settled already, from a cheaper entry
            gu = g[u] = rhs[u]
            st[u] = 2
            if c == 1:  # 1: NEAR
                enter, ku = gu + pen, top + penA
            else:
                enter, ku = gu, top
            o = kind[u]
            best = 0  # (the start is a branch of its own: a test inside the hot loop costs more)
            if o != START:  # keys by the table of u's kind
                for off, base, code, dk in by_kind[o][bp[u]]:
                    p = u + off
                    if st[p] != 2:
                        via = enter + base
                        if via < rhs[p]:
                            rhs[p] = via
                            bp[p] = code
                            k = ku + dk
                            if not best:
                                best = k
                            elif k < best:
                                push(heap, best)
                                best = k
                            else:
                                push(heap, k)
            else:  # the start: the search stops once every entry left has a larger k1
                stop = (gu + 1) << a
                for off, base, code in fresh[bp[u]]:
                    p = u + off
                    if st[p] != 2:
                        via = enter + base
                        if via < rhs[p]:
                            rhs[p] = via
                            bp[p] = code
                            push(heap, (via << a) + octile(cols[p] - sx, rows[p] - sy) * M + cl + p)
            if best:
                top = pushpop(heap, best)
                continue
        if not heap:
            break
        top = pop(heap)
    plan.g, plan.rhs, plan.bp, plan.heap, plan.km = g, rhs, bp, heap, 0
    plan.work = max(64, (st.count(2) - cls.count(2)) // 4)  # a repair's budget, see compute


def extract(plan: Plan, penalty: float) -> tuple | None:
    """The path from the start by the first-in-order rule, and its cost; None if out of
    reach.  The cost is counted along the path: straight steps + diagonal steps × √2 +
    entries next to a wall × penalty.  (Each step tries the neighbours in DIRS's order;
    by (A) and (B) of the module's docstring the first consistent one with the right g
    begins a cheapest path, and none before it does.)"""
    g, rhs, cls, goal = plan.g, plan.rhs, plan.cls, plan.goal
    x = plan.start
    gx = g[x]
    if gx >= BIG:
        return None
    lay = plan.lay
    cols, rows, steps, pen = lay.cols, lay.rows, lay.succs, plan.pen
    i0, j0 = plan.i0 - 1, plan.j0 - 1
    path = [(i0 + cols[x], j0 + rows[x])]
    straight = diagonal = near = 0
    while x != goal:
        for off, base, k in steps:
            y = x + off
            c = cls[y]
            if c != BLOCKED:
                t = gx - base - pen if c == NEAR else gx - base
                if g[y] == t and rhs[y] == t:
                    break
        else:
            raise AssertionError("planner state inconsistent")  # a bug, never bad input
        if k > 4:
            diagonal += 1
        else:
            straight += 1
        if c == NEAR:
            near += 1
        x, gx = y, t
        path.append((i0 + cols[x], j0 + rows[x]))
    return (straight + near * penalty) + diagonal * SQRT2, path
