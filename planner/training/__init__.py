"""Training the language-model planners and the world model (`embodied train ...`).

Examples and batches (`examples`), their tasks (`procedural_tasks`, `virtualhome_tasks`, with
`state_variants`), draft and plan-order augmentations (`drafts`, `plan_order`), the supervised loop
(`supervised`), batched equilibria (`equilibria`) and the equilibrium rounds
(`equilibrium_rounds`), and the world model's data and training (`world_model`). It imports
`planner.lm`, never the other way round.
"""
