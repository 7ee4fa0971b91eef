"""Plant growth (thesis chapter 4): align, segment, match, and later transport and interpolate."""
