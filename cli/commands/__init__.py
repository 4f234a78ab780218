"""One module per command; each turns options into calls on pure functions."""
