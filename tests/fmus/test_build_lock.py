"""Processes that build the same FMU at once compile it once (fmus.cache.build_lock)."""

from __future__ import annotations

import multiprocessing as mp


def _build(cache: str, barrier, out) -> None:
    import os

    os.environ["ROTORCOSIM_CACHE"] = cache
    from rotorcosim.fmus import build_fmu
    from rotorcosim.fmus.builder import last_build_info
    from rotorcosim.models.examples import first_order_lag

    component = first_order_lag()
    barrier.wait()  # both start building together
    path = build_fmu(component)
    out.put((str(path), last_build_info().cache_hit))


def test_two_processes_building_one_fmu_compile_it_once(tmp_path):
    ctx = mp.get_context("spawn")
    barrier, out = ctx.Barrier(2), ctx.Queue()
    procs = [ctx.Process(target=_build, args=(str(tmp_path), barrier, out)) for _ in range(2)]
    for p in procs:
        p.start()
    results = [out.get(timeout=120) for _ in procs]
    for p in procs:
        p.join(timeout=60)
        assert p.exitcode == 0
    paths = {path for path, _ in results}
    assert len(paths) == 1
    assert sorted(hit for _, hit in results) == [False, True]
    assert not list(tmp_path.rglob("*.tmp"))
