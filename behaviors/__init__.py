"""reasonnav.behaviors."""
