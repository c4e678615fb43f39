"""Playing a timed plan on a controller: the plan file (plan_file.py) and the player (player.py)."""
