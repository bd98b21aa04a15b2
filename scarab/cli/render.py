"""Draw a plan's dependency graph: data out (mermaid, dot text); files are the caller's job."""
from __future__ import annotations

_SHAPES = {"input": ("([", "])"), "output": ("[[", "]]"), "fold": ("[(", ")]"), "every": ("{{", "}}")}


def _label(n: dict) -> str:
    name = n.get("output") or n["name"]
    kind = n["kind"]
    return name if kind in ("lift", "input", "output") else f"{name}: {kind}"


def mermaid(plan: dict) -> str:
    lines = ["flowchart LR"]
    for n in plan["nodes"]:
        a, b = _SHAPES.get(n["kind"], ("[", "]"))
        text = _label(n).replace('"', "'")
        lines.append(f'  n{n["id"]}{a}"{text}"{b}')
    for n in plan["nodes"]:
        for t in n["triggers"]:
            lines.append(f"  n{t} --> n{n['id']}")
        for r in n["reads"]:
            lines.append(f"  n{r} -.-> n{n['id']}")
    return "\n".join(lines) + "\n"


def dot(plan: dict) -> str:
    shapes = {"input": "invhouse", "output": "house", "fold": "box3d", "every": "hexagon",
              "delay": "cds", "history": "cds", "switch": "diamond"}
    lines = [f'digraph "{plan["spec"]}" {{', "  rankdir=LR;", '  node [fontname="Helvetica", shape=box, style=rounded];']
    for n in plan["nodes"]:
        text = _label(n).replace('"', "'")
        tooltip = f'{n["type"]} ({n["loc"]})'.replace('"', "'")
        lines.append(f'  n{n["id"]} [label="{text}", shape={shapes.get(n["kind"], "box")}, tooltip="{tooltip}"];')
    for n in plan["nodes"]:
        for t in n["triggers"]:
            lines.append(f"  n{t} -> n{n['id']};")
        for r in n["reads"]:
            lines.append(f"  n{r} -> n{n['id']} [style=dashed];")
    lines.append("}")
    return "\n".join(lines) + "\n"
