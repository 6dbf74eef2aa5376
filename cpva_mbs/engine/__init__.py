"""The Exudyn adapter: the only package that imports Exudyn."""
from cpva_mbs.engine.tree import EXPLICIT, RawSolution, build_system, solve

__all__ = ["EXPLICIT", "RawSolution", "build_system", "solve"]
