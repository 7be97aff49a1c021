"""Numerical building blocks shared by every layer: rounding-aware eigenvalue decisions and the
one Riccati solver (each with its certificate)."""
