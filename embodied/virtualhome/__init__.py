"""VirtualHome-Env's apartments and programs as physical scenes and tasks for this robot."""
