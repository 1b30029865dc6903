"""Export of the model functions as C sources (depends on the model only)."""
