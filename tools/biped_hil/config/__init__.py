"""What a session is given: the scenario file, the robot's foot, the fault
plan, and what the programs publish about themselves (--list-params)."""
