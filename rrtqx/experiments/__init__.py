"""Experiments of Section VI: Monte-Carlo navigation trials, the Figure 5 sweep, executors, plots."""
