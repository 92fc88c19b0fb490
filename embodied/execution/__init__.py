"""Executors that run typed actions and return `SkillResult`s: symbolic (fast) and physical (skills)."""
