"""Judging a session from its files: gait and ZMP figures from truth.csv and
bus.log, the truth judge, and the per-cycle trace the figures read."""
