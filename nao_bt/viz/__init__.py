"""Viewer: meshcat live view and self-contained HTML replay."""
