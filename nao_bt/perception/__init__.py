"""Perception: camera images to estimates (ceiling-camera tracking, head-camera appearance features)."""
