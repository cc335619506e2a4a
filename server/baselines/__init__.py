"""The evidence beside the paper's method: deciders run in the server's process.

paper_python (decide.pl's rules in Python), planner (+ gridmap: the traditional
planner, strict and replanning), bug2 (the classical reactive navigator), and
navigation (the moves and perception they share).  Each drives the same Executor
protocol (server/actions/executor.py) as the decision program does over the wire.
"""
