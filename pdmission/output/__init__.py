"""Report formats, figures and progress: they read results and never plan."""
