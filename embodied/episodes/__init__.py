"""Episodes: execute a planner's script in a task's scene, feed failures back, score the result."""
