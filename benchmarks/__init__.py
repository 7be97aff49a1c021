"""On-demand speed and memory benchmarks of ridelab (not part of the test suite).

Run all with ``python -m benchmarks`` from the repository root, or one with
``python -m benchmarks simulation``.
"""
