"""`python -m app tree [--format ascii|unicode|dot|svg|png] [--out FILE]`: the whole decision
layer, rendered offline (no robot, no ROS): the tree's constructors touch no port."""

from __future__ import annotations

import argparse
import shutil
import sys
from pathlib import Path

import py_trees

from app.cell import CellConfig
from app.cli.errors import InputError
from skills.clock import ManualClock
from trees.root import create_root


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
    graph = py_trees.display.dot_tree(root)
    if fmt == "dot":
        text = graph.to_string()
        if args.out:
            _write(args.out, text)
        else:
            sys.stdout.write(text)
        return 0
    if shutil.which("dot") is None:
        raise InputError(f"--format {fmt} needs graphviz's 'dot' (Debian package graphviz); dot and ascii work without")
    out = Path(args.out or f"tree.{fmt}")
    out.parent.mkdir(parents=True, exist_ok=True)
    data = graph.create(format=fmt)
    out.write_bytes(data if isinstance(data, bytes) else data.encode())
    print(f"wrote {out}")
    return 0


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
