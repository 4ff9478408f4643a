"""Accuracy-against-time benchmark (scalebeam bench)."""
