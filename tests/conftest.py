"""Settings for the whole suite.

Hypothesis: no per-example deadline and no "too slow" health check. The machines are
shared and noisy (DEVELOPERS.md), so a timing limit inside a property test fails on load,
not on a wrong property; speed lives in benchmarks/.
"""

from hypothesis import HealthCheck, settings

settings.register_profile(
    "dbn", deadline=None, suppress_health_check=[HealthCheck.too_slow], print_blob=True
)
settings.load_profile("dbn")
