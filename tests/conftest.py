"""Session-wide settings of the test suite.

The persistent planner cache is off for every test (``SYNCGUARD_NO_CACHE``, inherited by the
worker processes the commands start): a test's outcome must not depend on what an earlier test
or run left on disk, nor may the suite write into the user's cache directory. The tests of the
cache give it a directory of their own (``--cache DIR`` or ``store.using``).
"""

from __future__ import annotations

import os

os.environ["SYNCGUARD_NO_CACHE"] = "1"
os.environ.pop("SYNCGUARD_CACHE_DIR", None)
