"""reasonnav.perception."""
