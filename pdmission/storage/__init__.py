"""Files that must never be half-written: atomic writes and the trained-model cache."""
