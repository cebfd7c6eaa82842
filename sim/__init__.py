"""reasonnav.sim."""
