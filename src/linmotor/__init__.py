"""linmotor: precision motion control of permanent-magnet linear motors."""

__version__ = "0.1.0"
