"""mechval: cross-validation of physics engines against exact classical mechanics."""

__version__ = "0.1.0"
