"""Studies over many sessions: sweep, campaign, tradeoff, lift, soak, loss,
convergence, the range audit and the refactoring guard."""
