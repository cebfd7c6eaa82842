"""TreeRunner's tick: the same as py_trees' BehaviourTree.tick, without the whole-tree walk."""

from __future__ import annotations

import py_trees
from py_trees.common import Status

from reasonnav.trees.runner import tick_tree


def _tree() -> py_trees.trees.BehaviourTree:
    seq = py_trees.composites.Sequence("seq", memory=True, children=[
        py_trees.behaviours.Success("a"),
        py_trees.behaviours.Running("b"),
        py_trees.behaviours.Success("c"),
    ])
    root = py_trees.composites.Selector("root", memory=False, children=[py_trees.behaviours.Failure("f"), seq])
    return py_trees.trees.BehaviourTree(root)


def test_lean_tick_matches_tree_tick_with_visitors_and_handlers() -> None:
    lean, full = _tree(), _tree()
    seen: dict[str, list[list[str]]] = {"lean": [], "full": []}
    for name, tree in (("lean", lean), ("full", full)):
        snap = py_trees.visitors.SnapshotVisitor()
        tree.visitors.append(snap)
        tree.add_post_tick_handler(lambda t, n=name, s=snap: seen[n].append(sorted(str(k) for k in s.visited)))
    for _ in range(3):
        tick_tree(lean)
        full.tick()
    assert lean.count == full.count == 3
    assert [n.status for n in lean.root.iterate()] == [n.status for n in full.root.iterate()]
    assert lean.root.status == Status.RUNNING
    # The snapshot visitor saw the same nodes (by position in the tree) on every tick.
    pos = {str(n.id): i for i, n in enumerate(lean.root.iterate())}
    pos_full = {str(n.id): i for i, n in enumerate(full.root.iterate())}
    assert [sorted(pos[k] for k in v) for v in seen["lean"]] == [sorted(pos_full[k] for k in v) for v in seen["full"]]


def test_a_full_visitor_gets_the_whole_tree() -> None:
    tree = _tree()

    class Count(py_trees.visitors.VisitorBase):
        def __init__(self) -> None:
            super().__init__(full=True)
            self.n = 0

        def run(self, behaviour: py_trees.behaviour.Behaviour) -> None:
            self.n += 1

    c = Count()
    tree.visitors.append(c)
    tick_tree(tree)
    assert c.n >= len(list(tree.root.iterate()))
