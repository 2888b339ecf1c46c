"""Command line: check a tree file, print it, write its .dot (and .svg where graphviz is installed)."""

from __future__ import annotations

import argparse
import shutil
import subprocess
import sys
from collections.abc import Sequence
from pathlib import Path

import py_trees

from nao_bt.bt import registry
from nao_bt.bt.nodes import NODES
from nao_bt.bt.xml_loader import load_tree
from nao_bt.cli.common import run_main
from nao_bt.errors import ConfigError
from nao_bt.io import atomic_write_bytes, atomic_write_text


def dot_text(root: py_trees.behaviour.Behaviour) -> str:
    """The tree in graphviz DOT format (py_trees' dot export; needs pydot, not graphviz).

    Args:
        root: the tree's root behaviour.

    Returns:
        The DOT source.
    """
    return str(py_trees.display.dot_tree(root).to_string())


def render_svg(dot_source: str, out: Path) -> bool:
    """Render DOT to SVG with graphviz's ``dot`` if it is on PATH.

    Args:
        dot_source: the DOT text.
        out: the .svg file to write.

    Returns:
        True if written, False if ``dot`` is not installed.

    Raises:
        ConfigError: if ``dot`` fails.
    """
    exe = shutil.which("dot")
    if exe is None:
        return False
    proc = subprocess.run([exe, "-Tsvg"], input=dot_source.encode("utf-8"), capture_output=True, timeout=60)
    if proc.returncode != 0:
        raise ConfigError(f"{out}: graphviz dot failed: {proc.stderr.decode(errors='replace').strip()}")
    atomic_write_bytes(out, proc.stdout)
    return True


def list_nodes() -> str:
    """Every node type a tree file may use, with its ports."""
    return "\n".join(registry.describe(s) for s in registry.NodeRegistry(NODES).specs())


def parse_args(argv: Sequence[str] | None) -> argparse.Namespace:
    """Parse the command line."""
    ap = argparse.ArgumentParser(
        prog="python -m nao_bt.tree",
        description="Check a BehaviorTree.CPP v4 tree file, print it, and write it as DOT (and SVG).",
    )
    ap.add_argument("tree", nargs="?", type=Path, help="tree XML file (e.g. trees/go_to_person.xml)")
    ap.add_argument("--dot", type=Path, default=None, help="DOT file to write (default: TREE's name with .dot, here)")
    ap.add_argument("--svg", action="store_true", help="also render an SVG beside the DOT file (needs graphviz)")
    ap.add_argument("--main", default=None, help="ID of the BehaviorTree to show (default: main_tree_to_execute)")
    ap.add_argument("--list", action="store_true", help="list every node type and its ports, then exit")
    return ap.parse_args(argv)


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command.

    Args:
        argv: arguments without the program name.

    Returns:
        Exit code: 0 on success (2 on bad input, through run_main).
    """
    args = parse_args(argv)
    if args.list:
        print(list_nodes())
        return 0
    if args.tree is None:
        raise ConfigError("no tree file given (usage: python -m nao_bt.tree TREE.xml [--dot OUT.dot] [--svg])")
    tree = load_tree(args.tree, main_tree=args.main)
    print(py_trees.display.unicode_tree(tree.root))
    dot_path = args.dot if args.dot is not None else Path(args.tree.stem + ".dot")
    if not dot_path.parent.is_dir():
        raise ConfigError(f"--dot {dot_path}: folder {dot_path.parent} does not exist")
    source = dot_text(tree.root)
    atomic_write_text(dot_path, source)
    print(f"wrote {dot_path}")
    if args.svg:
        svg = dot_path.with_suffix(".svg")
        if render_svg(source, svg):
            print(f"wrote {svg}")
        else:
            print("graphviz 'dot' is not installed: no SVG written (apt install graphviz)", file=sys.stderr)
    return 0


def cli() -> None:
    """Console-script entry point (nao-bt-tree)."""
    sys.exit(run_main(main))


if __name__ == "__main__":
    cli()
