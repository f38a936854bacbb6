"""Output: the HTML report, the plots, atomic writes and JSON-safe values."""
