"""What episodes leave behind: atomic files, rerun recordings, snapshots."""
