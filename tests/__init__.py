"""reasonnav.tests."""
