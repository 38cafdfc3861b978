"""engine/driver.SnapshotStack: the run's snapshots written into one array per
field (views of it in the result), against the stack of the same snapshots."""
from __future__ import annotations

import numpy as np

from sphimpact.engine.driver import SnapshotStack


def test_snapshots_equal_their_stack_past_the_expected_count():
    rng = np.random.default_rng(0)
    snaps = [{"x": rng.normal(size=7), "phase": rng.integers(0, 2, 7)} for _ in range(5)]
    st = SnapshotStack(2)                 # fewer than taken: it doubles twice
    for s in snaps:
        st.add(s)
        st.add(None)                      # (a rank other than 0 keeps nothing)
    got = st.arrays()
    assert st.cap == 8 and set(got) == {"x", "phase"}
    for k in got:
        ref = np.stack([s[k] for s in snaps])
        assert got[k].dtype == ref.dtype and np.array_equal(got[k], ref), k


def test_an_empty_stack_has_no_fields():
    assert SnapshotStack(3).arrays() == {}
