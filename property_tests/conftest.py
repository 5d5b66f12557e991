"""Hypothesis profiles: ``ci`` (small, deterministic; the default) and ``campaign`` (large, on demand).

Select with HYPOTHESIS_PROFILE=campaign python -m pytest property_tests
"""

import os

from hypothesis import HealthCheck, settings

settings.register_profile("ci", max_examples=40, derandomize=True, deadline=None, print_blob=True,
                          suppress_health_check=[HealthCheck.too_slow])
settings.register_profile("campaign", max_examples=5000, deadline=None, print_blob=True,
                          suppress_health_check=[HealthCheck.too_slow])
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))
