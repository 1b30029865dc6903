"""Baselines a user would otherwise reach for, each on the same limits as the OCPs:
the seed's 4-5-6-7 polynomials, TOPP-RA along the same path, and Ruckig."""
