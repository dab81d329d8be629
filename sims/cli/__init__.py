"""The ``crowdwalk`` command line and its benchmarks."""
