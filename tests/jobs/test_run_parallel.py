"""nsrt_sim.jobs.interrupts.run_parallel: the workers it starts."""

import concurrent.futures as cf

from nsrt_sim.jobs import interrupts


def test_no_more_workers_than_items(monkeypatch):
    # `--jobs 100000` on a two-run study forked a hundred thousand processes: the pool is
    # sized by the items, and every item still runs once
    sizes = []
    real = cf.ProcessPoolExecutor

    def recording(max_workers, **kw):
        sizes.append(max_workers)
        return real(max_workers=max_workers, **kw)

    monkeypatch.setattr(interrupts.cf, "ProcessPoolExecutor", recording)
    got = {}
    interrupts.run_parallel(abs, iter([-2, -3]), 100000, got.__setitem__)
    assert sizes == [2] and got == {-2: 2, -3: 3}
