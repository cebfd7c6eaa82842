"""reasonnav: human-like robot navigation in buildings made for humans (ReasonNav, CoRL 2025)."""

__version__ = "0.1.0"
