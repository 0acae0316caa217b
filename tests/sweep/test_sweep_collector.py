"""frozen_objects: the objects a sweep's process has made are left out of the cyclic collector's
walks for the block, and the collector is as it was after it (also after an error)."""

import gc

import pytest

from hilqual.sweep.collector import frozen_objects


@pytest.fixture(autouse=True)
def _collector_as_it_was():
    assert gc.isenabled() and gc.get_freeze_count() == 0
    yield
    gc.enable()
    gc.unfreeze()


def test_the_block_freezes_and_unfreezes():
    made_before = [[]]
    with frozen_objects():
        frozen = gc.get_freeze_count()
        assert frozen > 0
        assert not any(o is made_before for o in gc.get_objects())  # left out of the walks
    assert gc.get_freeze_count() == 0
    assert any(o is made_before for o in gc.get_objects())


def test_a_nested_block_freezes_what_was_made_since_and_the_outer_one_unfreezes():
    with frozen_objects():
        outer = gc.get_freeze_count()
        made_between = [[] for _ in range(1000)]
        with frozen_objects():
            assert gc.get_freeze_count() >= outer + len(made_between)
        assert gc.get_freeze_count() >= outer + len(made_between)  # still frozen
    assert gc.get_freeze_count() == 0


def test_an_error_in_the_block_unfreezes_too():
    with pytest.raises(RuntimeError):
        with frozen_objects():
            raise RuntimeError("a sample failed")
    assert gc.get_freeze_count() == 0
    with frozen_objects():  # and the next block is an outer one again
        assert gc.get_freeze_count() > 0
    assert gc.get_freeze_count() == 0


def test_a_collector_someone_else_set_is_left_alone():
    gc.disable()
    with frozen_objects():
        assert gc.get_freeze_count() == 0
    assert not gc.isenabled()
    gc.enable()
    gc.freeze()
    before = gc.get_freeze_count()
    with frozen_objects():
        pass
    assert gc.get_freeze_count() == before  # their frozen objects stay frozen
