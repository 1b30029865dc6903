"""Figures and animations of results already computed (matplotlib, imported lazily)."""
