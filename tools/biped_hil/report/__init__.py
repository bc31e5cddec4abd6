"""Figures and reports: the paper's figures and verdicts, the animation, the
fuzz report."""
