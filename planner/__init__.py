"""The equilibrium planner (torch + transformers).

It sees text only: the task, the scene description from `SymbolicState.describe()` and the feedback
history, and writes VirtualHome-style script lines. It arrives with its own issue; nothing here is
imported by the benchmark yet.
"""
