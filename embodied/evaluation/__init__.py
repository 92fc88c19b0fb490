"""`embodied evaluate`: run a planner over a split, in parallel, resumably; summarise and report."""
