"""The entry point of a worker process: ``python -m markovsys.evaluation._worker``.

A module of its own (not ``executors``), so that ``-m`` does not run a module the
package has already imported; the loop itself is
:func:`markovsys.evaluation.executors._worker_main`, so pickled classes are
``markovsys.evaluation.executors.Outcome``, not ``__main__.Outcome``.
"""

from markovsys.evaluation.executors import _worker_main

if __name__ == "__main__":
    _worker_main()
