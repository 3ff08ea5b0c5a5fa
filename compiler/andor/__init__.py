"""The AND/OR graph stage: a lowered Spec to its nodes, hyperarcs, tasks and precedence.

graph.py builds the graph and makes the checks only the whole graph can (alternatives covering
other parts, shared children, cycles); load.py reads a spec and checks its graph in one pass,
the entry point of every command that starts from a spec; views.py draws the graph as text,
dot or Mermaid.
"""
