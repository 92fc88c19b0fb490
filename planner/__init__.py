"""Planners: text in (task, scene description, feedback history), script lines out.

`planner.registry.PLANNERS` lists them: `oracle` (the expert plan, re-planned after failures),
`keyword` and `noop` (baselines), and the learned ones (torch + transformers, imported only when
asked for): `supervised`, `self-refine` and `equilibrium`. Nothing here imports MuJoCo.
"""
