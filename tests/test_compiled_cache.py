"""The compiled controller step is not run stale after a kernel it inlines changes."""

from armrl.control import step_kernel


def test_a_changed_dependency_flushes_the_cached_step(monkeypatch):
    cache = step_kernel.control_step._cache
    flushed = []
    monkeypatch.setattr(cache, "flush", lambda: flushed.append(True))
    stamp = step_kernel.Path(cache._cache_path) / "step_kernel.depends"
    good = stamp.read_text()
    step_kernel._drop_stale_step()
    assert not flushed  # the same sources: the cache stands
    stamp.write_text("a digest of other sources")
    try:
        step_kernel._drop_stale_step()
        assert flushed == [True]
        assert stamp.read_text() == good
    finally:
        stamp.write_text(good)
