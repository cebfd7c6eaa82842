"""reasonnav.trees."""
