"""Planners: text in (task, scene description, feedback history), script lines out.

`planner.registry.PLANNERS` lists them: `oracle` (the expert plan, re-planned after failures),
`keyword` and `noop` (baselines). The equilibrium planner (torch + transformers) arrives with its
own issue. Nothing here imports MuJoCo.
"""
