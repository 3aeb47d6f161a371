"""waterdrop: the kiosk app (CLI, scenes, paced main loop, sinks, reports)."""
