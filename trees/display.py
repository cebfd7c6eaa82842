"""Pictures of the tree: unicode on the terminal, dot / SVG / PNG files (``reasonnav tree``)."""

from __future__ import annotations

import shutil
from pathlib import Path

import py_trees

from reasonnav.trees.config import TreeConfig
from reasonnav.trees.root import create_root


def dot_available() -> bool:
    """Whether Graphviz's ``dot`` binary is on PATH (needed for SVG / PNG)."""
    return shutil.which("dot") is not None


def write_tree_files(root: py_trees.behaviour.Behaviour, out_dir: Path, name: str = "reasonnav_tree") -> dict[str, str]:
    """Write ``<name>.dot`` always, and ``.svg`` / ``.png`` when Graphviz is installed.

    Returns:
        Format -> path of each file written.
    """
    out_dir.mkdir(parents=True, exist_ok=True)
    if dot_available():
        return py_trees.display.render_dot_tree(root, name=name, target_directory=str(out_dir))
    graph = py_trees.display.dot_tree(root)
    path = out_dir / f"{name}.dot"
    graph.write(str(path))
    return {"dot": str(path)}


def show_tree(out_dir: Path | None = None, ablation: str = "full", printer: object = print) -> str:
    """Print the root tree as unicode and optionally write dot / SVG / PNG.

    Args:
        out_dir: folder for the files (None: print only).
        ablation: which ablation to build the tree for.
        printer: where lines go.

    Returns:
        The unicode text.
    """
    root = create_root(TreeConfig(ablation=ablation))
    text = py_trees.display.unicode_tree(root)
    printer(text)  # type: ignore[operator]
    if out_dir is not None:
        files = write_tree_files(root, Path(out_dir))
        for fmt, path in files.items():
            printer(f"wrote {fmt}: {path}")  # type: ignore[operator]
        if not dot_available():
            printer(  # type: ignore[operator]
                "note: Graphviz 'dot' is not installed, so only the .dot file was written; install it "
                "(apt-get install graphviz) and rerun for .svg / .png, or render the .dot elsewhere"
            )
    return text
