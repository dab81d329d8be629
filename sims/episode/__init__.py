"""An episode: the loop that re-plans and walks, its continuous-time collision check, and the
typed results it returns."""
