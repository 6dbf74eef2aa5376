"""What a user runs on top of single simulations: the one-case pipeline, the start-up, and
studies (grids, Monte-Carlo, optimisation, reports)."""
