"""`python -m app tree [--format ascii|unicode|dot|svg|png] [--out FILE]`: the whole decision
layer, rendered offline (no robot, no ROS): the tree's constructors touch no port."""

from __future__ import annotations

import argparse
import shutil
import sys
from pathlib import Path
from typing import Any

import py_trees
import pydot

from app.cell import CellConfig
from app.cli.commands import add_command
from app.cli.options import DEFAULT_CELL, Subparsers, output_file
from app.errors import InputError
from skills.clock import ManualClock
from trees.root import create_root, flows


def main(args: argparse.Namespace) -> int:
    cell = CellConfig.load(args.cell)
    root = create_root(cell, ManualClock())
    fmt = args.format
    if fmt in ("ascii", "unicode"):
        text = py_trees.display.ascii_tree(root) if fmt == "ascii" else box_drawn(py_trees.display.unicode_tree(root))
        if args.out:
            _write(args.out, text + "\n")
        else:
            sys.stdout.write(text + "\n")
        return 0
    suffixes = {"dot": (".dot", ".gv"), "svg": (".svg",), "png": (".png",)}[fmt]
    if args.out and Path(args.out).suffix.lower() not in suffixes:
        raise InputError(f"--out {args.out}: --format {fmt} writes a {' or '.join(suffixes)} file")
    if fmt == "dot":
        text = readable(py_trees.display.dot_tree(root)).to_string()
        if args.out:
            _write(args.out, text)
        else:
            sys.stdout.write(text)
        return 0
    if shutil.which("dot") is None:
        raise InputError(f"--format {fmt} needs graphviz's 'dot' (Debian package graphviz); dot and ascii work without")
    out = Path(args.out or f"tree.{fmt}")
    if args.split:
        _split(root, fmt, out)
    else:
        whole = py_trees.display.dot_tree(root)
        fold_repeats(whole, {}, "the first")
        _render(readable(whole), fmt, out)
    return 0


def _render(graph: Any, fmt: str, out: Path) -> None:
    out.parent.mkdir(parents=True, exist_ok=True)
    data = graph.create(format=fmt)
    out.write_bytes(data if isinstance(data, bytes) else data.encode())
    print(f"wrote {out}")


OVERVIEW_DEPTH = 4  # the overview: the root, its parts, the priorities and the flows of the tasks


SEPARATE_MIN = 15  # nodes: a subtree in two flows or more with at least this many gets a picture of its own


LEVELS = 7  # levels of nodes in one picture, root to leaves: a flow then fits 1920 px laid out across


def _split(root: Any, fmt: str, out: Path) -> None:
    """The overview (down to ``OVERVIEW_DEPTH``) in ``out``; a subtree that two flows or more
    share (``Choose object``) in its own picture, ``STEM-choose-object.FMT``; each flow
    (:func:`trees.root.flows`) in ``out``'s folder as ``STEM-pick-flow.FMT``; and where a picture would be
    deeper than ``LEVELS``, its subtrees at the last level in pictures of their own (named
    for them); what is drawn elsewhere is folded where it repeats (:func:`fold_repeats`), so
    that each picture fits a screen's width."""
    overview = readable(py_trees.display.dot_tree(root), f"The decision layer, down to its flows ({out.name})")
    _prune(overview, root.name, OVERVIEW_DEPTH)
    _render(overview, fmt, out)
    drawn = flows(root)
    parents = {id(c): n for n in root.iterate() for c in n.children}
    seen: dict[tuple[Any, ...], str] = {}  # a subtree drawn once is folded wherever else it is
    names: set[str] = set()

    def file_for(stem: str) -> str:
        n, name = 1, f"{out.stem}-{stem}{out.suffix}"
        while name in names:
            n += 1
            name = f"{out.stem}-{stem}-{n}{out.suffix}"
        names.add(name)
        return name

    def draw(top: Any, name: str, title: str) -> None:
        deep = [n for n, level in _levels(top)  # small ones stay: a picture of its own is for what would be folded
                if level == LEVELS - 1 and sum(1 for _ in n.iterate()) >= FOLD_MIN]  # fmt: skip
        later = []
        for node in deep:  # drawn on their own: registered first, so that this picture folds them
            graph = py_trees.display.dot_tree(node)
            children, _, labels, roots = _shape(graph)
            key = _signer(children, labels)(roots[0])
            if key not in seen:
                seen[key] = file_for(_stem(node.name))
                later.append((node, seen[key]))
        graph = py_trees.display.dot_tree(top)
        fold_repeats(graph, seen, name)
        _render(readable(graph, title), fmt, out.with_name(name))
        for node, file in later:
            draw(node, file, f"{node.name}, under {top.name} ({name})")

    for stem, shared in _shared(drawn):
        users = ", ".join(f.name.lower() for f in drawn if any(n is shared or _same(n, shared) for n in f.iterate()))
        draw(shared, file_for(stem), f"{shared.name}, as the {users} run it")
    for flow in drawn:
        above: list[str] = []
        node = flow
        while id(node) in parents:
            node = parents[id(node)]
            above.insert(0, node.name)
        draw(flow, file_for(_stem(flow.name)), f"{flow.name}, under {' / '.join(above)}")


def _stem(name: str) -> str:
    """A node's name as a file name's part: ``Not holding?`` -> ``not-holding``."""
    return "-".join("".join(c if c.isalnum() else " " for c in name.lower()).split())


def _levels(top: Any) -> list[tuple[Any, int]]:
    """Every node under ``top`` with its level (``top``: 0)."""
    out, stack = [], [(top, 0)]
    while stack:
        node, level = stack.pop()
        out.append((node, level))
        stack.extend((c, level + 1) for c in node.children)
    return out


def _same(a: Any, b: Any) -> bool:
    """Two subtrees of one name and shape."""
    return a.name == b.name and len(a.children) == len(b.children) and all(
        _same(x, y) for x, y in zip(a.children, b.children, strict=True))  # fmt: skip


def _shared(flows: list[Any]) -> list[tuple[str, Any]]:
    """The largest subtrees (``SEPARATE_MIN`` nodes or more) whose name two flows or more
    contain (none inside another), each shape of them once: (a file stem, its root). A second
    shape of one name (``Choose object`` asks for an object outside the areas when placing)
    gets its own, ``-2``."""

    def shape(node: Any) -> tuple[Any, ...]:
        return (node.name, tuple(shape(c) for c in node.children))

    flows_of: dict[str, set[int]] = {}
    shapes: dict[str, dict[tuple[Any, ...], Any]] = {}
    for i, flow in enumerate(flows):
        for node in flow.iterate():
            if node.children and sum(1 for _ in node.iterate()) >= SEPARATE_MIN:
                flows_of.setdefault(node.name, set()).add(i)
                shapes.setdefault(node.name, {}).setdefault(shape(node), node)
    roots = [(name, n) for name, by_shape in shapes.items() if len(flows_of[name]) > 1 for n in by_shape.values()]
    inside = {id(n) for _, r in roots for n in r.iterate() if n is not r}
    out: list[tuple[str, Any]] = []
    count: dict[str, int] = {}
    for name, node in roots:
        if id(node) in inside:
            continue
        count[name] = count.get(name, 0) + 1
        stem = _stem(name) + (f"-{count[name]}" if count[name] > 1 else "")
        out.append((stem, node))
    return out


def _prune(graph: Any, root_name: str, depth: int) -> None:
    """Drops the nodes deeper than ``depth`` below ``root_name`` (a mark says what is folded)."""
    children: dict[str, list[str]] = {}
    for edge in graph.get_edges():
        children.setdefault(edge.get_source().strip('"'), []).append(edge.get_destination().strip('"'))
    keep, level = {root_name}, [root_name]
    for _ in range(depth):
        level = [c for n in level for c in children.get(n, [])]
        keep.update(level)
    for edge in list(graph.get_edges()):
        if edge.get_destination().strip('"') not in keep:
            graph.del_edge(edge.get_source(), edge.get_destination())
    for node in list(graph.get_nodes()):
        name = node.get_name().strip('"')
        if name in ("graph", "node", "edge") or name.startswith("legend_"):
            continue
        if name not in keep:
            graph.del_node(node.get_name())
        elif children.get(name) and not any(c in keep for c in children[name]):
            node.set("label", f"{(node.get('label') or name).strip(chr(34))} (+{_count(children, name)} below)")


def _count(children: dict[str, list[str]], name: str) -> int:
    return sum(1 + _count(children, c) for c in children.get(name, []))


LEGEND = (  # py_trees' shapes and colours for each kind of node, as dot_tree draws them
    ("sequence", "box", "orange", "sequence: children in turn, until one fails"),
    ("selector", "octagon", "cyan", "selector: children in turn, until one succeeds"),
    ("parallel", "parallelogram", "gold", "parallel: children together (a race of snap servers)"),
    ("decorator", "ellipse", "ghostwhite", "decorator: changes its child's status"),
    ("behaviour", "ellipse", "gray", "behaviour: a check or an action"),
    (
        "synchronised",
        "parallelogram",
        "gold",
        "\u26a1 parallel, synchronised: a child that succeeded is not ticked again",
    ),
    ("folded", "box", "white", "(as in ...): the same subtree as there, folded"),
)
FOLD_MIN = 6  # nodes: a subtree repeated with at least this many is drawn once
FONT = "DejaVu Sans"
WRAP = 16  # characters per line of a node's label


def _shape(graph: Any) -> tuple[dict[str, list[str]], dict[str, Any], dict[str, str], list[str]]:
    """py_trees' dot graph as a tree: children by dot name (as pydot gives it, quoted), the
    nodes, their labels without py_trees' "*" (which only makes names unique), the roots."""
    children: dict[str, list[str]] = {}
    targets: set[str] = set()
    for edge in graph.get_edges():
        children.setdefault(edge.get_source(), []).append(edge.get_destination())
        targets.add(edge.get_destination())
    nodes = {n.get_name(): n for n in graph.get_nodes() if n.get_name() not in ("graph", "node", "edge")}
    labels = {name: _unquoted(n.get("label") or name).replace("*", "") for name, n in nodes.items()}
    return children, nodes, labels, [n for n in children if n not in targets]


def _unquoted(text: str) -> str:
    """A dot string without its surrounding quotes (one each side: ``"Say \\"given\\""``)."""
    return text[1:-1] if len(text) > 1 and text[0] == text[-1] == '"' else text


def _signer(children: dict[str, list[str]], labels: dict[str, str]) -> Any:
    """A subtree's shape, comparable across graphs: its root's label and its children's."""
    memo: dict[str, tuple[Any, ...]] = {}

    def sign(name: str) -> tuple[Any, ...]:
        if name not in memo:
            memo[name] = (labels.get(name, name), tuple(sign(c) for c in children.get(name, [])))
        return memo[name]

    return sign


def fold_repeats(graph: Any, seen: dict[tuple[Any, ...], str], where: str) -> int:
    """Each subtree of ``graph`` (py_trees' dot graph, before :func:`readable`) that repeats
    one drawn before (earlier in this graph, or in an earlier graph that shared ``seen``, or
    drawn on its own: ``seen`` says where) and has ``FOLD_MIN`` nodes or more is drawn as its
    root alone, "(as in ``where`` ...)"; the nodes folded away, counted."""
    children, nodes, labels, roots = _shape(graph)
    sign = _signer(children, labels)

    def below(name: str) -> list[str]:
        out, stack = [], list(children.get(name, []))
        while stack:
            out.append(stack.pop())
            stack.extend(children.get(out[-1], []))
        return out

    folded: list[str] = []

    def visit(name: str) -> None:
        key = sign(name)
        if key in seen and len(below(name)) + 1 >= FOLD_MIN:
            folded.append(name)
            return
        seen.setdefault(key, where)
        for c in children.get(name, []):
            visit(c)

    for root in roots:  # a graph's own root is never folded (a subtree drawn on its own starts there)
        seen.setdefault(sign(root), where)
        for c in children.get(root, []):
            visit(c)
    gone = 0
    for name in folded:
        under = below(name)
        for edge in list(graph.get_edges()):
            if edge.get_source() in (name, *under):
                graph.del_edge(edge.get_source(), edge.get_destination())
        for b in under:
            graph.del_node(b)
        text = f"{labels[name]} (as in {seen[sign(name)]}: {len(under)} nodes below, folded)"
        nodes[name].set("label", '"' + text.replace('"', '\\"') + '"')
        gone += len(under)
    return gone


def readable(graph: Any, title: str = "The decision layer (python -m app tree)") -> Any:
    """py_trees' dot graph, readable at 100 %: laid out left to right (the tree's depth across
    the page, its leaves down it, so a wide flow never shrinks the rest), named for what it
    is, the memory mark spelled ``(m)`` (fonts without the circled M draw an empty box), a
    font that every Debian machine has, and a legend of the shapes and colours."""
    graph.set_name("decision_layer")
    title += ". (m): with memory, it resumes its running child"
    for key, value in {"rankdir": "LR", "nodesep": "0.06", "ranksep": "0.2", "labelloc": "t", "fontsize": "14",
                       "label": title}.items():  # fmt: skip
        graph.set(key, value)
    for node in graph.get_nodes():
        if node.get_name() in ("graph", "node", "edge"):  # py_trees' defaults
            node.set("fontname", FONT)
            continue
        label = node.get("label")
        if label is not None:  # py_trees marks a repeated name with "*" (dot needs unique names): not shown
            text = label[1:-1] if len(label) > 1 and label[0] == label[-1] == '"' else label
            node.set("label", _wrapped(text.replace("\u24c2", "(m)").replace("\\n", " ").replace("*", "")))
        node.set("fontsize", "11")
        node.set("height", "0.3")
    legend = pydot.Cluster("legend", label="Legend", fontname=FONT, fontsize="12", style="rounded", color="gray50")
    for kind, shape, colour, words in LEGEND:
        legend.add_node(pydot.Node(f"legend_{kind}", label=_wrapped(words, 24), shape=shape, style="filled",
                                   fillcolor=colour, fontname=FONT, fontsize="11"))  # fmt: skip
    legend.set("rank", "same")  # one rank: stacked down the page beside the root
    graph.add_subgraph(legend)
    return graph


def _wrapped(label: str, width: int = WRAP) -> str:
    """A label broken into lines of about ``width`` characters (dot's ``\\n``): narrow nodes keep
    a deep tree within a screen's width."""
    import textwrap

    lines = textwrap.wrap(label.replace('\\"', '"'), width, break_long_words=False, break_on_hyphens=False)
    return '"' + "\\n".join(lines or [""]).replace('"', '\\"') + '"'


def box_drawn(text: str, indent: int = 4) -> str:
    """py_trees' text tree (children indented by ``indent`` spaces) with box-drawing lines
    joining each node to its parent: ``├──`` and ``└──``, ``│`` down the open branches."""
    lines = text.rstrip("\n").splitlines()
    depths = [(len(line) - len(line.lstrip(" "))) // indent for line in lines]
    out = []
    for i, (line, depth) in enumerate(zip(lines, depths, strict=True)):
        if depth == 0:
            out.append(line.lstrip(" "))
            continue
        prefix = ""
        for level in range(1, depth + 1):
            more = _has_sibling_below(depths, i, level)
            if level < depth:
                prefix += "│   " if more else "    "
            else:
                prefix += "├── " if more else "└── "
        out.append(prefix + line.lstrip(" "))
    return "\n".join(out)


def _has_sibling_below(depths: list[int], i: int, level: int) -> bool:
    """Whether a later line at ``level`` comes before the tree climbs above it."""
    for d in depths[i + 1 :]:
        if d < level:
            return False
        if d == level:
            return True
    return False


def _write(path: str, text: str) -> None:
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    Path(path).write_text(text, encoding="utf-8")


def add_parser(sub: Subparsers) -> None:
    """This command's options (``python -m app tree --help``)."""
    tree = add_command(sub, "tree")
    tree.add_argument("--format", choices=["ascii", "unicode", "dot", "svg", "png"], default="unicode",
                      help="text on the terminal, graphviz dot, or a picture")  # fmt: skip
    tree.add_argument("--out", type=output_file(), help="write to this file (svg/png default: tree.FORMAT)")
    tree.add_argument("--split", action="store_true",
                      help="svg, png: OUT shows the tree down to its flows; each flow beside it")  # fmt: skip
    tree.add_argument("--cell", default=str(DEFAULT_CELL), help="cell file")
    tree.set_defaults(run=main)
