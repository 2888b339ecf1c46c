"""The project's exception hierarchy: one root, one subclass per kind of bad input."""

from __future__ import annotations


class NaoBtError(Exception):
    """Root of every error nao_bt raises on purpose.

    The command lines catch this class, print its message (no traceback) and exit 2.
    Messages name the file, the field or line, and what was expected.
    """


class ConfigError(NaoBtError):
    """A world file, config value or command-line option is invalid."""


class MapFileError(NaoBtError):
    """A saved map (.npz) is missing, truncated, corrupted or of another version."""


class TrajectoryError(NaoBtError):
    """A trajectory CSV is missing, empty, or has bad columns or values."""


class TreeError(NaoBtError):
    """A behaviour-tree XML file is invalid (unknown node, bad port, cycle, ...)."""


class ImageError(NaoBtError):
    """An image file is missing, unreadable, empty or featureless."""
