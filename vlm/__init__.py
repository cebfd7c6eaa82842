"""reasonnav.vlm."""
