"""Benchmarks (``make bench``): timings and ratios measured side by side in one run."""
