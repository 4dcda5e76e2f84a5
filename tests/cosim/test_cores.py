"""Pools are sized to the cores this process may use, not the machine's."""

import os

import pytest

from rotorcosim.cosim.cores import usable_cores
from rotorcosim.cosim.master.base import _default_threads
from rotorcosim.cosim.sweep.ship import _default_workers


@pytest.mark.skipif(not hasattr(os, "sched_setaffinity"), reason="no CPU affinity here")
def test_a_process_confined_to_one_core_sizes_its_pools_to_one():
    before = os.sched_getaffinity(0)
    try:
        os.sched_setaffinity(0, {min(before)})
        assert usable_cores() == 1
        assert _default_workers() == 1 and _default_threads(4) == 1
    finally:
        os.sched_setaffinity(0, before)
    assert usable_cores() == len(before)
    assert _default_threads(1) == 1
