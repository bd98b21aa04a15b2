"""The grid planner on the mesh (3.8.2, 4.3.1): cheapest paths, the penalty near walls,
replanning that reuses its last search yet returns what a fresh one would, next_target."""
from __future__ import annotations

import heapq
import math

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from scarab.lib import dstar
from scarab.lib import mesh as M
from scarab.lib import planner as P
from scarab.lib.errors import NavigationError
from scarab.lib.search import astar

PROPS = settings(max_examples=60, deadline=None, derandomize=True, database=None,
                 suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
F = 10.0


def grid(blocked, threshold=0):
    """A mesh whose blocked squares are exactly ``blocked`` (radius 0, one point each)."""
    return M.make(F, 0.0, threshold).add([((i + 0.5) * F, (j + 0.5) * F) for i, j in sorted(blocked)])


def reference(mesh, penalty, start, goal):
    """The planner's graph built by hand and searched with the generic astar."""
    i0, j0, w, h = P._region(mesh, start, goal)

    def node(c):
        return i0 <= c[0] < i0 + w and j0 <= c[1] < j0 + h and (c == start or not mesh.blocked(c))

    def near(c):  # the start may be blocked: it then counts as next to a wall
        return any(mesh.blocked((c[0] + dx, c[1] + dy)) for dx in (-1, 0, 1) for dy in (-1, 0, 1) if dx or dy)

    def neighbours(c):
        return [(c[0] + dx, c[1] + dy) for dx, dy in dstar.DIRS if node((c[0] + dx, c[1] + dy))]

    def cost(a, b):
        return (math.sqrt(2) if a[0] != b[0] and a[1] != b[1] else 1.0) + (penalty if near(b) else 0.0)

    def octile(c):
        dx, dy = abs(c[0] - goal[0]), abs(c[1] - goal[1])
        return max(dx, dy) + (math.sqrt(2) - 1) * min(dx, dy)
    if mesh.blocked(goal):
        return None
    return astar(start, lambda c: c == goal, neighbours, cost, octile), cost


def exact_costs(mesh, penalty, start, goal):
    """Every square's cost to the goal in the planner's integer units (2^20 a square), by
    a plain Dijkstra over the graph built by hand, and the cost of a step a -> b."""
    i0, j0, w, h = P._region(mesh, start, goal)
    pen = round(penalty * dstar.SU)
    blocked = set(mesh.blocked_cells())
    near = {(i + dx, j + dy) for i, j in blocked for dx in (-1, 0, 1) for dy in (-1, 0, 1) if dx or dy}

    def node(c):
        return i0 <= c[0] < i0 + w and j0 <= c[1] < j0 + h and (c == start or c not in blocked)

    def step(a, b):
        return (dstar.DU if a[0] != b[0] and a[1] != b[1] else dstar.SU) + (pen if b in near else 0)
    best, queue = {goal: 0}, [(0, goal)]
    while queue:
        gv, v = heapq.heappop(queue)
        if gv > best[v]:
            continue
        for dx, dy in dstar.DIRS:
            u = (v[0] + dx, v[1] + dy)
            if node(u) and gv + step(u, v) < best.get(u, math.inf):
                best[u] = gv + step(u, v)
                heapq.heappush(queue, (best[u], u))
    return best, step, node


def first_in_order(mesh, penalty, start, goal):
    """The path the planner must return: from the start, each step to the first neighbour
    in the order of DIRS that begins a cheapest path (None: no path)."""
    if mesh.blocked(goal):
        return None
    best, step, node = exact_costs(mesh, penalty, start, goal)
    if start not in best:
        return None
    cells = [start]
    while cells[-1] != goal:
        x = cells[-1]
        cells.append(next((x[0] + dx, x[1] + dy) for dx, dy in dstar.DIRS
                          if (x[0] + dx, x[1] + dy) in best and (x[0] + dx, x[1] + dy) != start
                          and best[(x[0] + dx, x[1] + dy)] + step(x, (x[0] + dx, x[1] + dy)) == best[x]))
    return cells


def check_path(mesh, penalty, start, goal, found):
    """``found`` is a path of the planner's graph from start to goal, costing what it says,
    and the one the first-in-order rule picks among the cheapest."""
    ref = reference(mesh, penalty, start, goal)
    if ref is None or ref[0] is None:
        assert found is None
        return
    (best, _), cost = ref
    total, cells = found
    assert cells[0] == start and cells[-1] == goal
    assert all(max(abs(a[0] - b[0]), abs(a[1] - b[1])) == 1 and not mesh.blocked(b) for a, b in zip(cells, cells[1:]))
    assert math.isclose(total, sum(cost(a, b) for a, b in zip(cells, cells[1:])), rel_tol=1e-12)
    assert math.isclose(total, best, rel_tol=1e-9)
    assert cells == first_in_order(mesh, penalty, start, goal)


def check_band(mesh, penalty, start, goal, fresh=False):
    """What the path's rule relies on (dstar.py's docstring, (A)): after any plan, every
    square whose cost to the goal plus its octile distance to the start is at most the
    start's cost is consistent in the state kept, with its exact cost.  A fresh search
    settles exactly those squares."""
    if mesh.blocked(goal) or start == goal:
        return
    best, _, _ = exact_costs(mesh, penalty, start, goal)
    F = best.get(start, math.inf)
    memo = list(mesh._store.memos.values())[-1]  # the most recent last
    i0, j0, w, h = P._region(mesh, start, goal)
    band = set()
    for (i, j), cost in best.items():
        if cost + dstar.octile(i - start[0], j - start[1]) <= F:
            u = (j - j0 + 1) * (w + 2) + (i - i0 + 1)
            assert memo.g[u] == cost == memo.rhs[u], (i, j)
            band.add(u)
    if fresh:
        assert {u for u, g in enumerate(memo.g) if g < dstar.BIG} == band


# ---- cheapest paths ----------------------------------------------------------------
def frame(i0, j0, i1, j1):
    """The squares around [i0, i1] x [j0, j1]: a closed room, so no path leaves it."""
    return ({(i, j) for i in range(i0 - 1, i1 + 2) for j in (j0 - 1, j1 + 1)}
            | {(i, j) for i in (i0 - 1, i1 + 1) for j in range(j0, j1 + 1)})


def test_a_path_around_a_wall_computed_by_hand():
    # a room of 7 x 8 squares and a wall at x = 3 from y = 0 to 5: the way over is (3, 6)
    m = grid(frame(0, 0, 6, 7) | {(3, j) for j in range(0, 6)})
    cost, cells = P.path_cells(m, 0.0, (0, 0), (6, 0))
    # (0, 0) to (3, 6) is 3 diagonal and 3 straight steps, and so is (3, 6) to (6, 0)
    assert math.isclose(cost, 6 + 6 * math.sqrt(2))
    assert cells[0] == (0, 0) and cells[-1] == (6, 0) and (3, 6) in cells and len(cells) == 13
    assert P.path_cells(m, 0.0, (0, 0), (0, 0)) == (0.0, [(0, 0)])
    assert P.path_cells(m, 0.0, (0, 0), (3, 2)) is None  # the goal is blocked
    # without the room, the way under the wall through unknown (free) space is shorter
    cost, cells = P.path_cells(grid({(3, j) for j in range(0, 6)}), 0.0, (0, 0), (6, 0))
    assert math.isclose(cost, 4 + 2 * math.sqrt(2)) and (3, -1) in cells


def test_the_penalty_keeps_the_path_off_the_wall_when_it_can():
    # a wall along y = 0; going along y = 1 is next to it, y = 2 is clear
    m = grid({(i, 0) for i in range(0, 12)})
    plain, cells = P.path_cells(m, 0.0, (0, 1), (11, 1))
    assert plain == 11.0 and all(c[1] == 1 for c in cells)
    cost, cells = P.path_cells(m, 5.0, (0, 1), (11, 1))
    # step up, along y = 2, step down: 2 diagonals, 9 straight, 1 penalised entry (the goal)
    assert math.isclose(cost, 9 + 2 * math.sqrt(2) + 5.0)
    assert sum(1 for c in cells if c[1] == 1) == 2


def test_unknown_space_is_free_and_a_blocked_start_can_be_left():
    m = grid({(0, 0), (5, 5)})
    cost, cells = P.path_cells(m, 1.0, (0, 0), (40, -30))  # far outside the known squares
    assert cells[-1] == (40, -30) and math.isclose(cost, 10 + 30 * math.sqrt(2) + 1.0)
    enclosed = {(i, j) for i in range(-1, 2) for j in range(-1, 2)} - {(0, 0)}
    assert P.path_cells(grid(enclosed), 0.0, (0, 0), (9, 9)) is None
    assert P.path_cells(grid(enclosed), 0.0, (9, 9), (0, 0)) is None


def test_points_in_mm_plan_between_their_squares():
    m = grid({(3, j) for j in range(0, 6)})
    assert P.path(m, 0.0, (5.0, 5.0), (65.0, 9.9)) == P.path_cells(m, 0.0, (0, 0), (6, 0))


def test_planner_arguments_are_checked():
    m = grid({(1, 1)})
    with pytest.raises(NavigationError) as exc:
        P.path_cells(m, -1.0, (0, 0), (3, 3))
    assert str(exc.value) == "the penalty must be a number from 0 to 100 squares, got -1.0"
    with pytest.raises(NavigationError) as exc:
        P.path_cells(m, 0.0, (0.5, 0), (3, 3))
    assert str(exc.value) == "a mesh square is a pair of Ints (i, j), got (0.5, 0)"
    with pytest.raises(NavigationError) as exc:
        P.path_cells(m, 0.0, (0, 0), (5000, 5000))
    assert str(exc.value) == ("the region to search, 5016 x 5016 squares, is larger than 4194304 squares; "
                              "plan to a nearer goal or use a coarser mesh")


maps = st.integers(3, 14).flatmap(lambda n: st.tuples(
    st.sets(st.tuples(st.integers(0, n - 1), st.integers(0, n - 1)), max_size=n * n // 3),
    st.tuples(st.integers(-2, n + 1), st.integers(-2, n + 1)),
    st.tuples(st.integers(-2, n + 1), st.integers(-2, n + 1)),
    st.sampled_from([0.0, 0.5, 1.0, 3.0])))


@PROPS
@given(maps)
def test_the_planner_finds_what_the_generic_astar_finds_on_its_graph(case):
    blocked, start, goal, penalty = case
    m = grid(blocked)
    check_path(m, penalty, start, goal, P.path_cells(m, penalty, start, goal))
    check_band(m, penalty, start, goal, fresh=True)


# ---- replanning ----------------------------------------------------------------------
steps = st.lists(st.tuples(st.lists(st.tuples(st.integers(0, 13), st.integers(0, 13)), max_size=3),
                           st.tuples(st.integers(-1, 14), st.integers(-1, 14)),
                           st.integers(0, 100)), min_size=1, max_size=8)


@settings(PROPS, max_examples=200)
@given(st.sets(st.tuples(st.integers(0, 13), st.integers(0, 13)), max_size=50), steps,
       st.tuples(st.integers(0, 13), st.integers(0, 13)), st.sampled_from([0.0, 1.0, 0.5]))
def test_replanning_returns_exactly_what_a_fresh_search_returns(blocked, steps, goal, penalty):
    """Squares become blocked, the robot moves, older versions are planned on again: the
    memo may only save time.  A fresh lineage (a new mesh of the same points) has no memo."""
    versions = [(grid(blocked), set(blocked))]
    for extra, start, pick in steps:
        m, bl = versions[-1] if pick < 70 else versions[pick % len(versions)]
        m2 = m.add([((i + 0.5) * F, (j + 0.5) * F) for i, j in extra])
        versions.append((m2, bl | set(extra)))
        m, bl = versions[pick % len(versions)] if pick % 3 == 0 else versions[-1]
        got = P.path_cells(m, penalty, start, goal)
        check_band(m, penalty, start, goal)
        assert got == P.path_cells(grid(bl), penalty, start, goal)
        assert (got[1] if got else None) == first_in_order(m, penalty, start, goal)


def test_a_tie_that_appears_when_a_square_clears_is_broken_as_a_fresh_search_does():
    # a 4 x 4 room: only its 4 middle squares are not next to its walls.  Planning on the
    # older version clears (3, 3): (2, 2) is no longer next to a wall, so from (1, 2) the
    # step to (2, 2) ties the step to (2, 1) (then both pay one penalty, entering (3, 1)),
    # and comes first in DIRS
    room = grid(frame(0, 0, 3, 3))
    later = room.add([(35.0, 35.0)])
    assert P.path_cells(later, 1.0, (0, 3), (3, 1)) == (2 + 2 * math.sqrt(2), [(0, 3), (1, 2), (2, 1), (3, 1)])
    assert P.path_cells(room, 1.0, (0, 3), (3, 1)) == (2 + 2 * math.sqrt(2), [(0, 3), (1, 2), (2, 2), (3, 1)])
    assert P.path_cells(grid(frame(0, 0, 3, 3)), 1.0, (0, 3), (3, 1)) == P.path_cells(room, 1.0, (0, 3), (3, 1))


def test_a_predecessors_key_is_its_successors_plus_a_constant_of_the_step_and_kind():
    W = 40
    lay = dstar.Layout.get(W, 30)
    assert len(lay.by_kind) == len(dstar.kinds()) == 28
    for dh, tables in zip(dstar.kinds(), lay.by_kind):
        for bp, table in enumerate(tables):
            assert [e[:3] for e in table] == list(lay.fresh[bp])  # the same pruned predecessors
            for off, base, _, dk in table:
                k = next(k for k, e in enumerate(dstar.DIRS) if e[0] + e[1] * W == off)
                assert dk == (base << dstar.A) + dh[k] * dstar.M + off


@pytest.mark.parametrize("W, H", [(1, 1), (3, 2), (9, 17), (40, 30), (70, 5)])
def test_every_square_but_the_start_has_a_kind_that_tells_how_h_changes_around_it(W, H):
    # fresh reads a predecessor's key from the table of its successor's kind; the start has
    # none (its neighbours' keys are computed, and settling it sets the stop)
    lay = dstar.Layout(W, H)
    for sx, sy in {(0, 0), (W - 1, H - 1), (W // 2, H // 3), (W - 1, 0), (0, H - 1)}:
        got = lay.kinds(sx, sy)
        assert len(got) == W * H
        for u in range(W * H):
            dx, dy = u % W - sx, u // W - sy
            if dx == dy == 0:
                assert got[u] == dstar.START
                continue
            h = dstar.octile(dx, dy)
            assert dstar.kinds()[got[u]] == tuple(dstar.octile(dx + ex, dy + ey) - h for ex, ey in dstar.DIRS), (
                W, H, sx, sy, dx, dy)


def test_rebuilding_the_heap_keeps_every_live_entry(monkeypatch):
    monkeypatch.setattr(dstar, "COMPACT", 0)  # rebuild after every repair
    walls = frame(0, 0, 19, 19) | {(i, 10) for i in range(0, 17)}
    m, bl = grid(walls), set(walls)
    for k, (extra, start) in enumerate([((5, 5), (0, 0)), ((6, 12), (1, 0)), ((17, 10), (2, 1)),
                                        ((3, 3), (2, 2)), ((12, 15), (3, 3))]):
        m, bl = m.add([((extra[0] + 0.5) * F, (extra[1] + 0.5) * F)]), bl | {extra}
        assert P.path_cells(m, 0.5, start, (0, 19)) == P.path_cells(grid(bl), 0.5, start, (0, 19))
        (memo,) = m._store.memos.values()
        queued = {e & dstar.MASK for e in memo.heap}
        assert all(u in queued for u in range(len(memo.g)) if memo.g[u] != memo.rhs[u])


def count_fresh(monkeypatch):
    calls = []
    real = P.fresh
    monkeypatch.setattr(P, "fresh", lambda plan: (calls.append(1), real(plan)))
    return calls


def test_a_new_obstacle_on_the_path_is_repaired_not_searched_afresh(monkeypatch):
    blocked = frame(0, 0, 29, 29) | {(10, j) for j in range(0, 25)} | {(20, j) for j in range(5, 30)}
    m = grid(blocked)
    calls = count_fresh(monkeypatch)
    first = P.path_cells(m, 1.0, (0, 0), (29, 0))
    assert len(calls) == 1
    c = first[1][len(first[1]) // 3]
    m2 = m.add([((c[0] + 0.5) * F, (c[1] + 0.5) * F)])
    again = P.path_cells(m2, 1.0, (1, 1), (29, 0))  # and the robot has moved
    assert len(calls) == 1 and c not in again[1]
    assert again == P.path_cells(grid(blocked | {c}), 1.0, (1, 1), (29, 0)) and len(calls) == 2
    check_path(m2, 1.0, (1, 1), (29, 0), again)
    assert P.path_cells(m, 1.0, (0, 0), (29, 0)) == first  # the older version, as it was


def test_a_repair_larger_than_its_budget_gives_way_to_a_fresh_search(monkeypatch):
    blocked = frame(0, 0, 29, 29) | {(i, 15) for i in range(0, 29)}  # the gap: (29, 15)
    m = grid(blocked)
    calls = count_fresh(monkeypatch)
    first = P.path_cells(m, 0.0, (0, 0), (0, 29))
    (memo,) = m._store.memos.values()
    memo.work = 1  # as if blocking the gap would touch more squares than a search settles
    m2 = m.add([((29 + 0.5) * F, (15 + 0.5) * F)])
    assert P.path_cells(m2, 0.0, (0, 0), (0, 29)) is None and len(calls) == 2
    assert first is not None and P.path_cells(m, 0.0, (0, 0), (0, 29)) == first


# ---- next_target ---------------------------------------------------------------------
class Just:  # what the runtime passes for Just(v): an object with .value
    def __init__(self, value):
        self.value = value


def test_next_target_heads_for_the_square_after_the_nearest():
    m = M.make(30, 35, 3)
    plan = (3.0, [(0, 0), (1, 0), (2, 0), (3, 0)])
    assert P.next_target(m, None, (0.0, 0.0)) is None
    assert P.next_target(m, plan, (14.0, 16.0)) == (45.0, 15.0)    # nearest (0, 0): go to (1, 0)
    assert P.next_target(m, Just(plan), (70.0, 20.0)) == (105.0, 15.0)  # nearest (2, 0)
    assert P.next_target(m, plan, (500.0, 0.0)) == (105.0, 15.0)   # the last square: stay
    assert P.next_target(m, (0.0, [(5, 5)]), (0.0, 0.0)) == (165.0, 165.0)
    assert P.next_target(m, (0.0, []), (0.0, 0.0)) is None


# ---- the functions the language registers ------------------------------------------------
def arrows(t: str) -> int:
    depth = n = 0
    for a, b in zip(t, t[1:]):
        depth += (a == "(") - (a == ")")
        n += depth == 0 and a + b == "->"
    return n


def test_every_registered_function_takes_as_many_arguments_as_its_type_says():
    import inspect

    from scarab.lib import navigation
    names = [f[0] for f in navigation.FUNCTIONS]
    assert len(names) == len(set(names))
    for name, typ, fn, is_maybe, _ in navigation.FUNCTIONS:
        params = inspect.signature(fn).parameters.values()
        required = [p for p in params if p.default is p.empty and p.kind in (p.POSITIONAL_ONLY, p.POSITIONAL_OR_KEYWORD)]
        assert len(required) == arrows(typ), name
        assert typ.rsplit("-> ", 1)[-1].startswith("Maybe") == is_maybe, name


def test_maybe_results_are_wrapped_for_the_runtime():
    from scarab.lib import navigation
    from scarab.runtime.values import Just, to_json
    fns = navigation.builtins(Just)
    m = fns["mesh_add"](fns["mesh_make"](10.0, 0.0, 0), [(15.0, 5.0)])
    plan = fns["mesh_path_cells"](m, 0.0, (0, 0), (2, 0))
    assert plan == Just((2 * math.sqrt(2), [(0, 0), (1, 1), (2, 0)]))
    assert fns["next_target"](m, plan, (4.0, 4.0)) == Just((15.0, 15.0))
    assert fns["mesh_path_cells"](m, 0.0, (0, 0), (1, 0)) is None
    assert fns["mesh_bounds"](m) == Just(((1, 0), (1, 0))) and fns["mesh_bounds"](fns["mesh_make"](1, 0, 0)) is None
    assert fns["astar"](0, lambda n: n == 2, lambda n: [n + 1], lambda a, b: 1, lambda n: 2 - n) == Just((2, [0, 1, 2]))
    assert to_json(plan) == [2 * math.sqrt(2), [[0, 0], [1, 1], [2, 0]]]
    assert fns["points_show"](fns["points_parse"]("1,2;3.5,4")) == "1,2;3.5,4"


def test_the_library_imports_nothing_heavy():
    import subprocess
    import sys
    code = ("import sys, scarab.lib.navigation\n"
            "print(sorted(m for m in sys.modules if m.split('.')[0] in "
            "('networkx', 'pydantic', 'lark', 'numpy', 'yaml') or m.startswith(('scarab.runtime', 'scarab.compiler'))))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout == "[]\n"


def test_threads_planning_on_versions_of_one_mesh_get_what_one_thread_gets():
    import random
    import sys
    import threading
    walls = frame(0, 0, 29, 29) | {(i, 15) for i in range(0, 27)}
    rnd = random.Random(1)
    versions = [(grid(walls), set(walls))]
    for _ in range(20):
        c = (rnd.randrange(30), rnd.randrange(30))
        m, bl = versions[-1]
        versions.append((m.add([((c[0] + 0.5) * F, (c[1] + 0.5) * F)]), bl | {c}))
    got, failures = {}, []

    def work(seed):
        r = random.Random(seed)
        try:
            for _ in range(40):
                k, s = r.randrange(len(versions)), (r.randrange(30), r.randrange(15))
                got.setdefault((k, s), []).append(P.path_cells(versions[k][0], 0.5, s, (0, 29)))
        except Exception as exc:  # a race would show as an exception or a wrong result
            failures.append(exc)
    old = sys.getswitchinterval()
    sys.setswitchinterval(1e-5)
    try:
        threads = [threading.Thread(target=work, args=(i,)) for i in range(4)]
        for t in threads:
            t.start()
        for t in threads:
            t.join()
    finally:
        sys.setswitchinterval(old)
    assert not failures
    for (k, s), results in got.items():
        assert results == [P.path_cells(grid(versions[k][1]), 0.5, s, (0, 29))] * len(results)
