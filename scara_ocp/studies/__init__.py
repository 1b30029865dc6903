"""Studies: problem and sweep files, running the planners, writing results."""
