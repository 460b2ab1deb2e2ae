"""The ``fireline`` command: the composition root, the one place that imports every package."""

from gcs.cli._main import main

__all__ = ["main"]
