"""What several test modules share: scenes, tasks and tiny models (fixtures live in conftest.py)."""
