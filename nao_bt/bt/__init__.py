"""Behaviour tree: py_trees leaves and the BehaviorTree.CPP v4 XML loader."""
