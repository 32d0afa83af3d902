"""Generated artifacts of gearsym (see manifest.json)."""
