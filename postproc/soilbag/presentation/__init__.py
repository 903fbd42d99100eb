"""Figures, reports and progress display."""
