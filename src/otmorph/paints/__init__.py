"""Car paints: slice grid, colour spaces, statistics, reconstruction, mixing (chapters 2–3)."""
