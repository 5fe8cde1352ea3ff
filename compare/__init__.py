"""Comparison of simulated rollouts with linear theory: modal fits, reports, convergence."""
