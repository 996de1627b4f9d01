"""Where the shared real STEP models are (one place for tests and benchmarks: bench/models.py)."""

from bench.models import AS1, MODELS  # noqa: F401
