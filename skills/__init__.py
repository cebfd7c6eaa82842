"""reasonnav.skills."""
