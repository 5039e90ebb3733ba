"""The paper's experiments as functions: each returns results, claims and figures."""
