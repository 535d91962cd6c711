"""Stability theory of any stationary damped gyric system M q'' + (G + D) q' + K q = 0."""
