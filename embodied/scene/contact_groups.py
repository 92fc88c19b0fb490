"""Collision bitmasks shared by the robot MJCF, the scene builder and the state readout.

MuJoCo collides two geoms when (contype1 & conaffinity2) or (contype2 & conaffinity1). With the
values below: static scenery and articulated parts touch props and the robot; props touch
everything; the floor touches only props (the base hovers 2 cm above it); robot geoms never touch
each other, which filters self-collisions out. `assets/robot/robot.xml` uses ROBOT.
"""

from __future__ import annotations

STATIC_BIT = 1
PROP_BIT = 2
ROBOT_BIT = 4
FLOOR_BIT = 8

STATIC = (STATIC_BIT, PROP_BIT | ROBOT_BIT)
PROP = (PROP_BIT, STATIC_BIT | PROP_BIT | ROBOT_BIT | FLOOR_BIT)
ROBOT = (ROBOT_BIT, STATIC_BIT | PROP_BIT)
FLOOR = (FLOOR_BIT, PROP_BIT)
VISUAL = (0, 0)

VISUAL_GROUP = 2  # geom group of visual-only geoms
COLLISION_GROUP = 0
HIDDEN_GROUP = 3  # geoms that collide but are not drawn by default (the floor plane)
REGION_SITE_GROUP = 4  # sites marking surfaces and interiors (hidden by default)
