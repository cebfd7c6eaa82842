"""reasonnav.navigation."""
