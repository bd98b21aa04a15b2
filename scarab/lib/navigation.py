"""The navigation library as the language sees it: each function's name, type and Python.

``FUNCTIONS`` lists them for the runtime's table of built-in functions; ``builtins(Just)``
gives the callables, with Maybe results wrapped in the runtime's ``Just`` (this layer
cannot import it).  Types are in Scarab's notation; ``Mesh`` and ``Points`` are opaque
values (``scarab.lib.mesh.Mesh``, ``scarab.lib.points.Points``), printed by their
``to_json``.  ``c`` in ``dijkstra`` and ``astar`` is any value that can be a dictionary
key: an Int, Float, String, tag, or a tuple of them.  Every function that can fail
raises a ``ScarabError`` (``NavigationError``, or ``MapFormatError`` from
``points_parse``) whose message says what is wrong; see docs/library.md.
"""
from __future__ import annotations

from typing import Any, Callable

from . import planner, points, search
from . import mesh as mesh_

PATH = "Maybe (Float, List (Int, Int))"
#: the opaque types of these signatures, and the class of their values
CLASSES = {"Mesh": mesh_.Mesh, "Points": points.Points}
OPAQUE = tuple(CLASSES)

# (name, type, function, its result is a Maybe, it can fail)
FUNCTIONS: tuple[tuple[str, str, Callable, bool, bool], ...] = (
    ("points_of", "List (Float, Float) -> Points", points.points_of, False, True),
    ("points_add", "Points -> List (Float, Float) -> Points", lambda ps, new: ps.add(new), False, True),
    ("points_list", "Points -> List (Float, Float)", lambda ps: ps.items(), False, False),
    ("points_count", "Points -> Int", len, False, False),
    ("points_parse", "String -> Points", points.parse, False, True),
    ("points_show", "Points -> String", points.show, False, False),
    ("mesh_make", "Float -> Float -> Int -> Mesh", mesh_.make, False, True),
    ("mesh_add", "Mesh -> List (Float, Float) -> Mesh", lambda m, new: m.add(new), False, True),
    ("mesh_add_points", "Mesh -> Points -> Mesh", lambda m, ps: m.add(ps), False, False),
    ("mesh_blocked", "Mesh -> (Int, Int) -> Bool", lambda m, c: m.blocked(c), False, False),
    ("mesh_near", "Mesh -> (Int, Int) -> Bool", lambda m, c: m.near(c), False, False),
    ("mesh_count", "Mesh -> (Int, Int) -> Int", lambda m, c: m.count(c), False, False),
    ("mesh_cell", "Mesh -> (Float, Float) -> (Int, Int)", lambda m, p: m.cell_of(p), False, True),
    ("mesh_centre", "Mesh -> (Int, Int) -> (Float, Float)", lambda m, c: m.centre(c), False, False),
    ("mesh_blocked_cells", "Mesh -> List (Int, Int)", lambda m: m.blocked_cells(), False, False),
    ("mesh_counts", "Mesh -> List ((Int, Int), Int)", lambda m: m.counts(), False, False),
    ("mesh_bounds", "Mesh -> Maybe ((Int, Int), (Int, Int))", lambda m: m.bounds, True, False),
    ("mesh_size", "Mesh -> Int", len, False, False),
    ("mesh_path", f"Mesh -> Float -> (Float, Float) -> (Float, Float) -> {PATH}", planner.path, True, True),
    ("mesh_path_cells", f"Mesh -> Float -> (Int, Int) -> (Int, Int) -> {PATH}", planner.path_cells, True, True),
    ("next_target", f"Mesh -> {PATH} -> (Float, Float) -> Maybe (Float, Float)", planner.next_target, True, True),
    ("dijkstra", "c -> (c -> Bool) -> (c -> List c) -> (c -> c -> number) -> Maybe (number, List c)",
     search.dijkstra, True, True),
    ("astar", "c -> (c -> Bool) -> (c -> List c) -> (c -> c -> number) -> (c -> number) -> Maybe (number, List c)",
     search.astar, True, True),
)


def builtins(just: Callable[[Any], Any]) -> dict[str, Callable]:
    """Name -> callable for the runtime's table, Maybe results made ``just(value)``/None."""
    def maybe(fn: Callable) -> Callable:
        def call(*args):
            r = fn(*args)
            return None if r is None else just(r)
        call.__name__ = getattr(fn, "__name__", "call")
        return call
    return {name: (maybe(fn) if is_maybe else fn) for name, _, fn, is_maybe, _ in FUNCTIONS}
