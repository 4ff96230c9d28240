"""Offline estimation tooling: recorded data in, a tuned estimator out (`twin estimator tune`)."""
