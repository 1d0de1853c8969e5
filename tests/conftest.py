"""Shared pytest configuration.

``tests/models`` holds behavioural models that tests load on purpose (some are
broken on purpose), so doctest collection must not import them.

Shared spec fixtures: a spec text that several test files wrote out the same is a
fixture here.

Two fixtures make a test quicker without changing what it checks, for the tests that
ask for them by name (never autouse): ``jobs_in_process`` (jobs of executors made by name
run in the test's process) and ``undrawn_figures`` (figures made but not drawn); see
``tests/quick.py`` for when each may be used.

One BLAS thread per test process: ``pytest -n auto`` runs one process per core, and
OpenBLAS would start a thread per core in each; on the small matrices of these tests
those threads mostly wait for each other. On the 2-core machine under load a 3-state
``run`` took 2.9 s with the default against 0.65 s with one thread, and
``tests/test_tolerance.py`` 43 s of CPU against 16 s. Set before NumPy loads (the
variables are inherited by the worker processes); a value set outside is kept.

Markers (registered in pyproject.toml): ``jsbsim`` on the tests that fly the King Air in
JSBSim, ``slow`` on those that took more than 5 s on the 2-core machine; both are set
below by node id, so that a test file need not change to be marked. ``-m "not slow"``
gives the quick run.
"""

import os
import sys

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")
if "numpy" in sys.modules:  # loaded before this file (by a plugin): limit it in place
    try:
        from threadpoolctl import threadpool_limits  # type: ignore[import-untyped]
    except ImportError:  # pragma: no cover - the test extras install scikit-learn
        pass
    else:
        threadpool_limits(int(os.environ["OPENBLAS_NUM_THREADS"]))

import pytest
import quick

collect_ignore_glob = ["models/*", "data/*"]

#: one component ``a`` with one mode, ``a.failed`` at rate 1 per hour: the chain
#: nominal -> a.failed, with p_nominal(t) = exp(-t)
ONE_FAILURE = ("markovsys: 1\nname: one\n"
               "components: [{name: a, modes: [{name: failed, rate: 1.0}]}]\n")


@pytest.fixture
def one_failure_chain():
    """The chain of :data:`ONE_FAILURE`."""
    from markovsys.chain import build_chain
    from markovsys.spec import loads_spec

    return build_chain(loads_spec(ONE_FAILURE))


@pytest.fixture
def jobs_in_process():
    """:func:`quick.jobs_in_process` for the test."""
    with quick.jobs_in_process():
        yield


@pytest.fixture
def undrawn_figures():
    """:func:`quick.undrawn_figures` for the test."""
    with quick.undrawn_figures():
        yield


#: node-id prefixes of the tests that fly the King Air in JSBSim (in process or in the
#: evaluation's workers)
JSBSIM = (
    "tests/kingair/test_scenario.py",
    "tests/kingair/test_controller.py",
    "tests/kingair/test_extended.py",
    "tests/kingair/test_propulsion.py",
    "tests/kingair/test_validation.py::test_two_engine_climb",
    "tests/kingair/test_trends.py::test_nominal_ps_rises_with_span",
    "tests/test_readme.py::test_the_flow_from_python_runs_as_written",
    "tests/test_study.py::TestReducedKingAir",
    "tests/test_golden.py::test_commands_match_the_golden_outputs[king-air]",
)
#: node-id prefixes of the tests that took more than 5 s (setup or call) on the 2-core
#: machine, measured file by file with --durations under a load of 8 agents (a load
#: average of about 13); refresh from the --durations=15 of CI's log
SLOW = (
    *JSBSIM,
    # AVL runs (optvl): whole files, since a shared fixture's cost falls on whichever test
    # runs first (test_trends' aero fixture 30 s, test_kingair_aero's polar 20 s)
    "tests/kingair/test_kingair_aero.py",
    "tests/kingair/test_avl_sweep.py",
    "tests/kingair/test_trends.py",
    "tests/test_evaluation.py::TestResume::test_sigkill_then_rerun",
    "tests/test_evaluation.py::TestExecutorsAgree::test_same_results",
    "tests/test_statespace.py::TestProperties::test_generator_rows_sum_to_zero_and_mass_is_conserved",
    "tests/test_statespace.py::TestProperties::test_sequence_states_sum_to_aggregated_states",
    "tests/test_sensitivity.py::TestProbabilitySensitivity::test_methods_agree[stiff]",
    "tests/test_sensitivity.py::TestIntervalAverageSensitivity::test_against_finite_differences[stiff]",
    "tests/test_docs.py::test_the_site_builds_strictly",
    "tests/test_docs.py::test_python_blocks_run[docs/optimisation.md]",
    "tests/test_readme.py::test_the_readme_spec_runs",
)


def pytest_collection_modifyitems(config, items):
    for item in items:
        nodeid = item.nodeid
        if nodeid.startswith(JSBSIM):
            item.add_marker(pytest.mark.jsbsim)
        if nodeid.startswith(SLOW):
            item.add_marker(pytest.mark.slow)
