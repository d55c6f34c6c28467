"""How a plan is made: solvers and their pipeline, clearance, detours, and the runner's named steps."""
