"""Session-wide settings of the test suite.

SIGINT is deliverable (see below). The persistent planner cache is off for every test
(``SYNCGUARD_NO_CACHE``, inherited by the worker processes the commands start): a test's
outcome must not depend on what an earlier test or run left on disk, nor may the suite write
into the user's cache directory. The tests of the cache give it a directory of their own
(``--cache DIR`` or ``store.using``).
"""

from __future__ import annotations

import os
import signal

os.environ["SYNCGUARD_NO_CACHE"] = "1"
os.environ.pop("SYNCGUARD_CACHE_DIR", None)

# A suite started as a background job of a non-interactive shell (`cmd &` in a CI script)
# inherits SIGINT ignored, and so would every command a test starts: syncguard keeps an ignored
# SIGINT ignored (the Unix rule for background jobs), and the Ctrl-C tests would wait for an
# exit that never comes. The tests send SIGINT on purpose, so the suite takes it back.
if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
    signal.signal(signal.SIGINT, signal.default_int_handler)
