"""What is built on plans: comparisons, line-ups, station placement, the workspace, statistics."""
