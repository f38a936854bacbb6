"""The events: the performance events, the E&EC and the metrics computed on runs."""
