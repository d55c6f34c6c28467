"""What is built on plans: comparisons, line-ups, station coverage, the workspace, statistics."""
