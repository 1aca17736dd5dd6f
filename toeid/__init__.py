"""toeid: passive toe and transmission identification, and gait cost prediction."""

#: The installed version (the package metadata's, see pyproject.toml's dynamic version).
__version__ = "0.1.0"

__all__ = ["__version__"]
