"""reasonnav.prompts."""
