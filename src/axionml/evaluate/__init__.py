"""Evaluation: Table-1 metrics, the Bayes-optimal and peak-search baselines, controls, the ensemble rule, prediction."""
