"""Planners: text in (task, scene description, feedback history), script lines out.

`planner.registry.PLANNERS` lists them: `oracle` (the expert plan, re-planned after failures),
`keyword` and `noop` (baselines), and the learned ones (torch + transformers, imported only when
asked for): `supervised`, `self-refine` and `equilibrium`. The interface (`base`), the registries
(`registry`, `world_models`), the baselines and the oracle are torch-free; `planner.lm` is the
learned planners and world model at inference, `planner.training` their training. Nothing here
imports MuJoCo.
"""
