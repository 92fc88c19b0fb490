"""Tasks: specs with goals, procedural templates, expert plans from a classical planner, datasets."""
