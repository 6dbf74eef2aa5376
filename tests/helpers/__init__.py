"""Shared test helpers (no tests): reference kinematics, model-file edits, worker processes, chirps."""
