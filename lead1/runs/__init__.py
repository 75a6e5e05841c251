"""Experiments: one trial, jobs and where they run, results files, reports, reproduce and
sweep."""
