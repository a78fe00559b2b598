"""Force and brake commands: scenario schedules now, the real-time aircraft model later (§2.3)."""
