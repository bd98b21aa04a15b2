"""The navigation library's values: the mesh (3.8.1), the obstacle points and their map
text (3.7), and the generic Dijkstra and A* (3.8.2)."""
from __future__ import annotations

import math
import os
import pickle
import random
import subprocess
import sys

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from scarab.errors import ScarabError
from scarab.lib import mesh as M
from scarab.lib import points as P
from scarab.lib import search as S
from scarab.lib.errors import MapFormatError, NavigationError

PROPS = settings(max_examples=60, deadline=None, derandomize=True, database=None,
                 suppress_health_check=[HealthCheck.too_slow])
ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


# ---- the mesh: hand-computed counts ------------------------------------------------
def wall_mesh():
    """Figure 3.7's parameters (fineness 30, threshold 3), the Khepera's radius 35 mm,
    and a wall of 10 points along y = 0 from x = 0 to x = 90."""
    return M.make(30, 35, 3).add([(float(x), 0.0) for x in range(0, 100, 10)])


@pytest.mark.parametrize("cell, count", [
    ((1, 0), 10),    # [30,60]x[0,30]: every point is within 30 of it along y = 0
    ((1, -1), 10),   # the same from below: the wall lies on its top edge
    ((1, 1), 6),     # 30 above: dx <= sqrt(35^2 - 30^2) = 18.03, so x = 20..70
    ((1, 2), 0),     # 60 above: too far
    ((4, 0), 1),     # [120,150]: only x = 90, 30 away
    ((4, 1), 0),     # (90, 0) to its corner (120, 30): 42.4 > 35
    ((-1, 0), 4),    # [-30,0]: x = 0, 10, 20, 30
    ((-2, 0), 1),    # [-60,-30]: x = 0 only
    ((3, 1), 2),     # [90,120]x[30,60]: 30 above, x = 80 and 90 within 18.03
])
def test_counts_of_a_wall_computed_by_hand(cell, count):
    m = wall_mesh()
    assert m.count(cell) == count
    assert m.blocked(cell) == (count > 3)


def test_blocked_squares_and_bounds_of_the_wall():
    m = wall_mesh()
    blocked = m.blocked_cells()
    assert (-1, 0) in blocked and (1, 0) in blocked and (1, 1) in blocked
    assert (-2, 0) not in blocked and (3, 1) not in blocked and (4, 0) not in blocked
    assert all(m.count(c) > 3 for c in blocked)
    assert m.bounds == ((-2, -2), (4, 1))  # 35 mm reach: two squares below y = 0, one above
    counts = dict(m.counts())
    assert counts[(1, 0)] == 10 and (1, 2) not in counts and len(m) == 10
    assert m.near((0, 2)) and not m.near((1, 1)) and not m.near((4, 4))


def test_a_point_exactly_r_from_a_square_counts_and_one_beyond_does_not():
    m = M.make(30, 35, 0)
    # (85, 15) is 35 from square (4, 0) = [120,150]x[0,30]
    assert m.add([(85.0, 15.0)]).count((4, 0)) == 1
    assert m.add([(84.9, 15.0)]).count((4, 0)) == 0
    # (129, 2) is 21 and 28 from the corner (150, 30) of square (5, 1): exactly 35
    assert m.add([(129.0, 2.0)]).count((5, 1)) == 1
    assert m.add([(128.9, 2.0)]).count((5, 1)) == 0


def test_squares_of_negative_points_and_their_centres():
    m = M.make(30, 35, 3)
    assert m.cell_of((-0.1, -30.0)) == (-1, -1)
    assert m.cell_of((-30.1, 29.9)) == (-2, 0)
    assert m.centre((-1, -1)) == (-15.0, -15.0)
    assert m.centre((2, -3)) == (75.0, -75.0)


def test_the_mesh_grows_with_far_points_and_the_older_version_stays_small():
    m1 = M.make(30, 35, 3).add([(0.0, 0.0)] * 4)
    m2 = m1.add([(30000.0, -15000.0)] * 5)
    assert m1.bounds == ((-2, -2), (1, 1))
    assert m2.bounds == ((-2, -502), (1001, 1))
    assert m2.blocked((1000, -500)) and m2.blocked((0, 0))
    assert not m1.blocked((1000, -500)) and m1.count((1000, -500)) == 0
    # squares -2..1 on each axis are within 35 of (0, 0), but not the four corners (42.4)
    ring = [(i, j) for i in range(-2, 2) for j in range(-2, 2) if not (i in (-2, 1) and j in (-2, 1))]
    assert m1.blocked_cells() == ring and len(ring) == 12


def test_mesh_arguments_are_checked():
    cases = [((0, 35, 3), "the mesh's fineness must be more than 0 mm, got 0"),
             ((math.inf, 35, 3), "the mesh's fineness must be a finite number of mm, got inf"),
             ((30, -1, 3), "the robot radius must be 0 mm or more, got -1"),
             ((30, 35, -1), "the mesh threshold must be an Int of 0 or more, got -1"),
             ((30, 35, 2.5), "the mesh threshold must be an Int of 0 or more, got 2.5")]
    for args, message in cases:
        with pytest.raises(NavigationError) as exc:
            M.make(*args)
        assert str(exc.value) == message
    m = M.make(30, 35, 3)
    with pytest.raises(NavigationError) as exc:
        m.add([(1.0, math.nan)])
    assert str(exc.value) == "obstacle point (1.0, nan) is not finite"
    with pytest.raises(NavigationError) as exc:
        m.blocked((1, "2"))
    assert str(exc.value) == "a mesh square is a pair of Ints (i, j), got (1, '2')"
    assert isinstance(exc.value, ScarabError)


def test_mesh_values_compare_pickle_and_print_by_content():
    a = M.make(30, 35, 3).add([(5.0, 5.0), (100.0, 40.0)])
    b = M.make(30, 35, 3).add([(100.0, 40.0)]).add([(5.0, 5.0)])
    assert a == b and a != a.add([(0.0, 0.0)]) and a != M.make(30, 35, 2).add([(5.0, 5.0), (100.0, 40.0)])
    c = pickle.loads(pickle.dumps(a))
    assert c == a and c._store is not a._store
    c.add([(0.0, 0.0)] * 9)
    assert a.count((0, 0)) == 1
    # (45, 45) is the centre of square (1, 1): it reaches the 3 x 3 squares around it
    # (their corners are 21.2 away) and no further (the next ones are 45 away)
    assert M.make(30, 35, 3).add([(45.0, 45.0)] * 4).to_json() == {
        "fineness": 30, "radius": 35, "threshold": 3, "points": 4,
        "bounds": [[0, 0], [2, 2]], "blocked": [[i, j] for i in range(3) for j in range(3)]}


# ---- the mesh: every version stays as it was made ----------------------------------
def reference_counts(points, f=10.0, r=12.0):
    """Counts computed from scratch, square by square (the rule of 3.8.1)."""
    out = {}
    for x, y in points:
        for i in range(math.floor((x - r) / f) - 1, math.floor((x + r) / f) + 2):
            for j in range(math.floor((y - r) / f) - 1, math.floor((y + r) / f) + 2):
                dx = max(i * f - x, 0.0, x - (i + 1) * f)
                dy = max(j * f - y, 0.0, y - (j + 1) * f)
                if dx * dx + dy * dy <= r * r:
                    out[(i, j)] = out.get((i, j), 0) + 1
    return out


coords = st.integers(-400, 400).map(float)
batches = st.lists(st.lists(st.tuples(coords, coords), min_size=1, max_size=6), min_size=1, max_size=12)


@PROPS
@given(batches, st.randoms(use_true_random=False))
def test_old_mesh_versions_read_as_they_were_made(batches, rnd):
    versions = [(M.make(10.0, 12.0, 1), [])]
    for batch in batches:
        base, pts = versions[rnd.randrange(len(versions))]  # add to any version, not only the newest
        versions.append((base.add(batch), pts + batch))
        for _ in range(2):  # read old and new ones in any order: each read reroots
            m, pts = versions[rnd.randrange(len(versions))]
            ref = reference_counts(pts)
            assert dict(m.counts()) == ref
            assert m.blocked_cells() == sorted(c for c, n in ref.items() if n > 1)
    for m, pts in versions:
        assert dict(m.counts()) == reference_counts(pts) and len(m) == len(pts)


# ---- obstacle points and the map text ------------------------------------------------
def test_the_reports_map_text_round_trips():
    ps = P.parse("0,0;10,20;20,30")
    assert ps.items() == [(0.0, 0.0), (10.0, 20.0), (20.0, 30.0)]
    assert P.show(ps) == "0,0;10,20;20,30"
    assert P.show(P.points_of([(1.5, -2.25), (1e20, 0.1)])) == "1.5,-2.25;1e+20,0.1"
    assert P.parse(" 1 , 2 ;\n3,4\n").items() == [(1.0, 2.0), (3.0, 4.0)]
    assert len(P.parse("  \n")) == 0 and P.show(P.EMPTY) == ""


@PROPS
@given(st.lists(st.tuples(st.floats(allow_nan=False, allow_infinity=False),
                          st.floats(allow_nan=False, allow_infinity=False)), max_size=30))
def test_map_text_round_trips_every_finite_point(points):
    back = P.parse(P.show(P.points_of(points))).items()
    assert back == [(float(x), float(y)) for x, y in points]


@pytest.mark.parametrize("text, message, index, offset, line, col", [
    ("0,0;1,x;2,2", "1:5: map entry 2 (character 4): 'x' is not a number (in '1,x'); write each point as x,y",
     2, 4, 1, 5),
    ("1,2;;3,4", "1:5: map entry 2 (character 4): the entry is empty; entries are x,y separated by ';' "
     "with none left blank", 2, 4, 1, 5),
    ("0,0;\n 1,2,3", "2:2: map entry 2 (character 6): expected two numbers x,y, got 3 fields in '1,2,3'",
     2, 6, 2, 2),
    ("5,5;6,6;7", "1:9: map entry 3 (character 8): expected two numbers x,y, got 1 field in '7'", 3, 8, 1, 9),
    ("1,nan", "1:1: map entry 1 (character 0): 'nan' is not a finite number (in '1,nan')", 1, 0, 1, 1),
])
def test_a_bad_map_entry_is_named_with_its_place(text, message, index, offset, line, col):
    with pytest.raises(MapFormatError) as exc:
        P.parse(text)
    e = exc.value
    assert str(e) == message
    assert (e.index, e.offset, e.line, e.col) == (index, offset, line, col)


def test_points_check_what_they_are_given():
    with pytest.raises(NavigationError) as exc:
        P.points_of([(1.0, 2.0), (3.0,)])
    assert str(exc.value) == "an obstacle point must be a pair of numbers (x, y), got (3.0,)"
    with pytest.raises(NavigationError) as exc:
        P.EMPTY.add([(math.inf, 0.0)])
    assert str(exc.value) == "obstacle point (inf, 0.0) is not finite"


@PROPS
@given(st.lists(st.lists(st.tuples(coords, coords), max_size=5), min_size=1, max_size=15),
       st.randoms(use_true_random=False))
def test_old_points_values_keep_their_points(batches, rnd):
    versions = [(P.EMPTY, [])]
    for batch in batches:
        base, ref = versions[rnd.randrange(len(versions))]
        versions.append((base.add(batch), ref + batch))
    for ps, ref in versions:
        assert ps.items() == ref and list(ps) == ref and len(ps) == len(ref)
        assert pickle.loads(pickle.dumps(ps)) == ps
        assert ps.to_json() == [[x, y] for x, y in ref]


def test_appending_to_the_newest_points_shares_the_list():
    a = P.points_of([(0.0, 0.0)])
    b = a.add([(1.0, 1.0)])
    c = b.add([(2.0, 2.0)])
    assert a._items is b._items is c._items  # the newest extends in place: O(new points)
    d = b.add([(9.0, 9.0)])                  # b was extended already: d copies
    assert d._items is not c._items and c.items()[-1] == (2.0, 2.0) and d.items()[-1] == (9.0, 9.0)


# ---- Dijkstra and A* ---------------------------------------------------------------
ROAD = {"a": {"b": 7, "c": 9, "f": 14}, "b": {"a": 7, "c": 10, "d": 15}, "c": {"a": 9, "b": 10, "d": 11, "f": 2},
        "d": {"b": 15, "c": 11, "e": 6}, "e": {"d": 6, "f": 9}, "f": {"a": 14, "c": 2, "e": 9}}


def test_dijkstra_on_the_classic_example():
    found = S.dijkstra("a", lambda n: n == "e", lambda n: list(ROAD[n]), lambda a, b: ROAD[a][b])
    assert found == (20, ["a", "c", "f", "e"])
    assert S.dijkstra("a", lambda n: n == "a", lambda n: list(ROAD[n]), lambda a, b: ROAD[a][b]) == (0, ["a"])
    assert S.dijkstra("a", lambda n: n == "z", lambda n: list(ROAD[n]), lambda a, b: ROAD[a][b]) is None


def test_ties_go_to_the_first_queued_whatever_the_hash_seed():
    code = ("from scarab.lib.search import dijkstra\n"
            "g = {'s': ['x', 'y', 'z'], 'x': ['t'], 'y': ['t'], 'z': ['t'], 't': []}\n"
            "print(dijkstra('s', lambda n: n == 't', lambda n: g[n], lambda a, b: 1))\n")
    outs = {subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True,
                           env={**os.environ, "PYTHONHASHSEED": seed}).stdout for seed in ("1", "2", "3")}
    assert outs == {"(2, ['s', 'x', 't'])\n"}


def grid_graph(blocked, n):
    diag = math.sqrt(2)

    def neighbours(c):
        x, y = c
        return [(x + dx, y + dy) for dx in (-1, 0, 1) for dy in (-1, 0, 1)
                if (dx or dy) and 0 <= x + dx < n and 0 <= y + dy < n and (x + dx, y + dy) not in blocked]

    def cost(a, b):
        return diag if a[0] != b[0] and a[1] != b[1] else 1.0
    return neighbours, cost


grids = st.integers(2, 12).flatmap(lambda n: st.tuples(
    st.just(n), st.sets(st.tuples(st.integers(0, n - 1), st.integers(0, n - 1)), max_size=n * n // 3),
    st.tuples(st.integers(0, n - 1), st.integers(0, n - 1)), st.tuples(st.integers(0, n - 1), st.integers(0, n - 1))))


@PROPS
@given(grids)
def test_dijkstra_and_astar_agree_and_astar_expands_no_more(grid):
    n, blocked, start, goal = grid
    blocked = blocked - {start, goal}
    neighbours, cost = grid_graph(blocked, n)

    def octile(c):
        dx, dy = abs(c[0] - goal[0]), abs(c[1] - goal[1])
        return max(dx, dy) + (math.sqrt(2) - 1) * min(dx, dy)
    d, nd = S.search(start, lambda c: c == goal, neighbours, cost)
    a, na = S.search(start, lambda c: c == goal, neighbours, cost, octile)
    assert (d is None) == (a is None)
    if d is not None:
        assert math.isclose(d[0], a[0], rel_tol=1e-12)
        for p in (d[1], a[1]):  # each is a path of the graph from start to goal with that cost
            assert p[0] == start and p[-1] == goal
            assert all(b in neighbours(a_) for a_, b in zip(p, p[1:]))
            assert math.isclose(sum(cost(a_, b) for a_, b in zip(p, p[1:])), d[0], rel_tol=1e-12)
        assert na <= nd


def test_astar_expands_fewer_squares_than_dijkstra_in_the_open():
    neighbours, cost = grid_graph(set(), 30)
    d, nd = S.search((0, 0), lambda c: c == (29, 29), neighbours, cost)
    a, na = S.search((0, 0), lambda c: c == (29, 29), neighbours, cost,
                     lambda c: math.sqrt(2) * min(29 - c[0], 29 - c[1]) + abs(c[0] - c[1]))
    assert math.isclose(d[0], 29 * math.sqrt(2)) and math.isclose(a[0], d[0])
    assert na == 29 and nd > 800


def test_search_errors_say_what_is_wrong(monkeypatch):
    with pytest.raises(NavigationError) as exc:
        S.dijkstra(0, lambda n: n == 3, lambda n: [n + 1], lambda a, b: -1)
    assert str(exc.value) == "the cost from 0 to 1 must be a number of 0 or more, got -1"
    with pytest.raises(NavigationError) as exc:
        S.astar(0, lambda n: n == 3, lambda n: [n + 1], lambda a, b: 1, lambda n: math.nan)
    assert str(exc.value) == "the heuristic of 0 must be a number of 0 or more, got nan"
    with pytest.raises(NavigationError) as exc:
        S.dijkstra([0], lambda n: False, lambda n: [], lambda a, b: 1)
    assert str(exc.value) == "search nodes must be Ints, Floats, Strings, or tuples of them (unhashable type: 'list')"
    monkeypatch.setattr(S, "MAX_EXPANSIONS", 50)
    with pytest.raises(NavigationError) as exc:
        S.dijkstra(0, lambda n: n < 0, lambda n: [n + 1], lambda a, b: 1)
    assert str(exc.value) == ("the search expanded 50 nodes without reaching a goal; bound the graph "
                              "(neighbours) or check the goal test")


def test_infinite_costs_are_missing_edges_and_zero_costs_are_fine():
    g = {0: [1, 2], 1: [3], 2: [3], 3: []}
    c = {(0, 1): math.inf, (0, 2): 0, (1, 3): 0, (2, 3): 5}
    assert S.dijkstra(0, lambda n: n == 3, lambda n: g[n], lambda a, b: c[(a, b)]) == (5, [0, 2, 3])
    rnd = random.Random(3)
    assert S.astar(0, lambda n: n == 3, lambda n: g[n], lambda a, b: c[(a, b)], lambda n: 0.0 * rnd.random()) \
        == (5, [0, 2, 3])


def test_a_mesh_whose_init_failed_is_refused_in_words_by_what_reads_it(run_spec):
    # found by the fuzz test: mesh_make(0.0, ...) fails, so the fold holds its type's zero,
    # and a function given it said AttributeError and stopped the run at its start
    out, program = run_spec("""
        name: nomesh
        inputs: {pts: "List (Float, Float)"}
        signals:
          mesh: {fold: pts, init: "mesh_make(0.0, 35.0, 3)", step: "mesh_add(mesh, pts)"}
        outputs:
          n: len(mesh_blocked_cells(mesh))
    """, [(0.5, "pts", [(1.0, 2.0)])])
    none = "is not a Mesh: the signal that should hold one has none (did its init fail?)"
    assert [(f.t, f.node, f.location.split(":", 1)[1], f.message) for f in program.faults] == [
        (0.0, "mesh", "4:3", "the mesh's fineness must be more than 0 mm, got 0.0"),
        (0.0, "output:n", "6:3", f"mesh_blocked_cells: argument 1 {none}"),
        (0.5, "mesh", "4:3", f"mesh_add: argument 1 {none}"),
    ]
    assert out == []  # nothing it could compute was sent
