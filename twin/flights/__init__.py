"""Scripted flights, `twin fly`, plots, video and benches over the plant, autopilot and onboard loop."""
