"""Scripted flights, `twin fly`, plots, video and benches over the plant and its loops."""
