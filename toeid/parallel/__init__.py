"""Where independent evaluations run: here, on a local Dask cluster, or on the user's."""

from toeid.parallel.engine import Engine, EngineOptions, Progress
from toeid.parallel.scheduler import SCHEDULER_ENV

__all__ = ["SCHEDULER_ENV", "Engine", "EngineOptions", "Progress"]
