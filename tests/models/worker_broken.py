"""A test model that imports in the parent process but not in a worker process."""

import os

if os.environ.get("MARKOVSYS_TEST_BREAK_WORKER"):
    raise ImportError("the simulator library is missing on this worker")


class Model:
    name = "worker-broken"
    version = "1"

    def evaluate(self, failed_modes, design, options):
        return {"g": 1.0}
