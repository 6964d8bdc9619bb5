"""Python client of vibration-service (see README.md)."""

from ._client import Client, ProblemError

__all__ = ["Client", "ProblemError"]
