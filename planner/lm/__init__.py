"""Language-model planners and the learned world model at inference (torch + transformers).

Prompt text (`text`), id schemes (`id_schemes`), the tokenizer and model (`tokenizer`, `model`),
the script grammar as a logits processor (`grammar`), decoding one or many prompts (`decoding`,
`batch_decoding`), the inner loop (`fixed_point`), the planners (`planners`) and the learned world
model (`world_model`). Nothing here imports `planner.training`: sampling never needs training.
"""
