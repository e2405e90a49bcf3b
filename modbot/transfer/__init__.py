"""Transfer: whether a simulated elite will keep its fitness on the bench (the risk check)."""
