"""The study pipeline: grids, sweeps on an executor into the SQLite store, full-body validation
of a sample, and the report."""
