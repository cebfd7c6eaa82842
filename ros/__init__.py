"""reasonnav.ros."""
