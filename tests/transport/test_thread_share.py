"""Threads shared by concurrent solves: the share follows the solves running, bytes never change."""

import numpy as np
import pytest
from scipy.spatial import cKDTree

from otmorph.transport import ThreadShare, priced_sinkhorn, query_threads, sparse_sinkhorn
from otmorph.transport import _dual_bound as dual_bound_module
from otmorph.transport import _priced_sinkhorn as priced_module
from otmorph.transport import _sinkhorn as sinkhorn_module


def test_a_share_divides_its_threads_among_the_solves_running():
    share = ThreadShare(np.int64(4))  # any whole number, as a config or Snakemake gives it
    assert share.now() == 4  # nothing running yet: a solve alone gets everything
    with share.solving():
        assert share.now() == 4
        with share.solving():
            assert share.now() == 2
            with share.solving():
                assert share.now() == 1  # never below one
            assert share.now() == 2
        assert share.now() == 4


def test_a_solve_that_fails_gives_its_place_back():
    share = ThreadShare(2)
    with share.solving():
        with pytest.raises(RuntimeError), share.solving():
            raise RuntimeError("solver failed")
        assert share.now() == 2


class _ChangingShare(ThreadShare):
    """A share whose answer changes at every question, as other solves start and end."""

    def __init__(self):
        super().__init__(3)
        self.answers = []

    def now(self) -> int:
        self.answers.append(1 + len(self.answers) % 3)
        return self.answers[-1]


def _leaf(rng, n, m):
    u, v = rng.uniform(-1, 1, n), rng.uniform(0, 1, n)
    x = np.column_stack([0.3 * u * np.sin(np.pi * v), v, 0.05 * v**2])
    u, v = rng.uniform(-1, 1, m), rng.uniform(0, 1, m)
    y = np.column_stack([0.4 * u * np.sin(np.pi * v), 1.1 * v, 0.05 * v**2])
    return x, y


def test_the_priced_route_asks_before_every_run_and_certificate_and_its_bytes_do_not_change(
    rng, monkeypatch
):
    monkeypatch.setattr(sinkhorn_module, "PARALLEL_EDGES", 0)  # thread even this small problem
    x, y = _leaf(rng, 500, 600)
    alone = priced_sinkhorn(x, y, threads=1)
    # the certificates' k-d tree queries run on the share's answer of the moment
    asked_by_queries = []

    class _Tree(cKDTree):
        def query(self, *arguments, **options):
            asked_by_queries.append(options["workers"])
            return super().query(*arguments, **options)

    certificates = []

    def counted(*arguments, **options):
        certificates.append(len(share.answers) - 1)  # asked just before the call
        return dual_bound_module.certificate(*arguments, **options)

    monkeypatch.setattr(dual_bound_module, "cKDTree", _Tree)
    monkeypatch.setattr(priced_module, "certificate", counted)
    share = _ChangingShare()
    shared = priced_sinkhorn(x, y, threads=share)
    assert len(share.answers) == shared.diagnostics["rounds"] + len(certificates)
    assert shared.diagnostics["rounds"] > 1 and certificates
    assert set(share.answers) == {1, 2, 3}
    # each certificate's queries took the answer given just before it; lifted queries made
    # outside a certificate (the coarse guide's) keep one thread
    given = {share.answers[asked] for asked in certificates}
    assert given <= set(asked_by_queries) <= given | {1}
    assert shared.plan.data.tobytes() == alone.plan.data.tobytes()
    assert shared.diagnostics == alone.diagnostics


def test_query_threads_are_scoped_and_checked():
    assert dual_bound_module._QUERY_WORKERS.get() == 1
    with query_threads(3):
        assert dual_bound_module._QUERY_WORKERS.get() == 3
        with pytest.raises(RuntimeError), query_threads(2):
            raise RuntimeError("a certificate failed")
        assert dual_bound_module._QUERY_WORKERS.get() == 3
    assert dual_bound_module._QUERY_WORKERS.get() == 1
    for count in (0, -1, 1.5, True, None):
        with pytest.raises(ValueError, match="count"), query_threads(count):
            pass


def test_plain_sinkhorn_takes_a_share_too(rng, monkeypatch):
    monkeypatch.setattr(sinkhorn_module, "PARALLEL_EDGES", 0)
    x, y = _leaf(rng, 300, 350)
    share = _ChangingShare()
    shared = sparse_sinkhorn(x, y, threads=share)
    assert share.answers == [1]  # one kernel for the whole solve
    assert shared.plan.data.tobytes() == sparse_sinkhorn(x, y, threads=2).plan.data.tobytes()


@pytest.mark.parametrize("threads", [0, -1, True, 1.5, "2", None])
def test_bad_thread_counts_are_refused_by_name(rng, threads):
    x, y = _leaf(rng, 30, 40)
    with pytest.raises(ValueError, match="threads"):
        priced_sinkhorn(x, y, threads=threads)
    with pytest.raises(ValueError, match="threads"):
        sparse_sinkhorn(x, y, threads=threads)


@pytest.mark.parametrize("total", [0, True, 2.0])
def test_a_share_needs_a_whole_positive_count(total):
    with pytest.raises(ValueError, match="total"):
        ThreadShare(total)
