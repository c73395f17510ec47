"""A pytest plugin for :mod:`analysis.mutate.coverage_map`: each test's setup, call and
teardown run under the test's node id as coverage.py's dynamic context, so that what a
fixture executes for a test (a module's shared simulation, say) counts for the test that
set it up, not for no test (coverage's own ``test_function`` contexts begin only when the
test function is entered)."""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

import coverage
import pytest


def _switch(item: Any) -> None:
    cov = coverage.Coverage.current()
    if cov is not None:
        cov.switch_context(item.nodeid)


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_setup(item: Any) -> Iterator[None]:
    _switch(item)
    yield


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_call(item: Any) -> Iterator[None]:
    _switch(item)
    yield


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_teardown(item: Any) -> Iterator[None]:
    _switch(item)
    yield
