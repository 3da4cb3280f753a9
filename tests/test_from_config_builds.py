"""Every filter class builds its own kind from a vehicle file: ``ScheduledFilter.from_config``
the scheduled build (not the fixed prefix), refused for a file that asks for none."""
from pathlib import Path

import numpy as np
import pytest

from slipguard import SafetyFilter, ScheduledFilter
from slipguard.vehicles.config import envelope_path_for, write_vehicle_variant

# Same generated C under another prefix, compiled with the same flags: the outputs agree to
# rounding (1e-12 relative; in practice they are the same bits).
RTOL = 1e-12


@pytest.mark.slow
def test_scheduled_from_config_is_the_scheduled_build(tmp_path):
    """Also after the same file's fixed build went into the same cache (each build its own
    folder: the scheduled one once looked for its files in the fixed build's)."""
    path = write_vehicle_variant(tmp_path / "copied.toml", "copied_", scheduled=True)
    f = SafetyFilter.from_config(path, envelope_path=envelope_path_for("marty"),
                                 cache=tmp_path / "cache")
    g = ScheduledFilter.from_config(path, envelope_path=envelope_path_for("marty"),
                                    cache=tmp_path / "cache")
    assert f.prefix == "copied_" and g.prefix == "copied_sched_" and g.variant == "backup"
    ref = ScheduledFilter()
    rng = np.random.default_rng(7)
    for _ in range(200):
        x = np.array([rng.uniform(-1, 1), rng.uniform(-0.6, 0.6), rng.uniform(4, 12),
                      rng.uniform(-0.5, 0.5), rng.uniform(0, 800)])
        u = np.array([rng.uniform(-5, 5), rng.uniform(-5000, 5000)])
        mu = rng.uniform(0.2, 1.0)
        got, gi = g.step(x, u, mu)
        want, wi = ref.step(x, u, mu)
        np.testing.assert_allclose(got, want, rtol=RTOL, atol=1e-12)
        assert gi.status == wi.status and gi.recovery == wi.recovery  # exact: integer
        np.testing.assert_allclose([gi.h, gi.blend], [wi.h, wi.blend], rtol=RTOL, atol=1e-12)


def test_scheduled_from_config_refuses_a_file_without_one(tmp_path):
    path = write_vehicle_variant(tmp_path / "plain.toml", "plain_")  # scheduled = false
    with pytest.raises(ValueError, match="asks for no scheduled build"):
        ScheduledFilter.from_config(path, envelope_path=envelope_path_for("marty"),
                                    cache=tmp_path / "cache")


def _build_in(args) -> list[float]:
    """In a fresh process: build the vehicle file's filter into the cache, answer one state."""
    path, cache = args
    f = SafetyFilter.from_config(path, cache=cache)
    u, _ = f.step([0.1, -0.1, 8.0, 0.0, 100.0], [0.2, 100.0])
    return [float(v) for v in u]


@pytest.mark.slow
def test_two_processes_building_one_filter_at_once_both_get_it(tmp_path):
    """Two processes asking for the same new filter at the same moment (its envelope fit, its
    codegen and compile) both get a working filter and the same answer, and the cache holds
    one finished folder per item: no half-written folder is ever used or left behind."""
    import multiprocessing  # a spawn pool: each process imports slipguard afresh

    roadster = Path(__file__).parent / "data" / "roadster.toml"
    cache = tmp_path / "cache"
    with multiprocessing.get_context("spawn").Pool(2) as pool:
        first, second = pool.map(_build_in, [(roadster, cache)] * 2)
    assert first == second  # exact: same-machine
    leftovers = [p.name for p in cache.iterdir() if p.name.startswith(".")]
    assert not leftovers, leftovers
    assert len([p for p in cache.iterdir() if p.name.startswith("envelope-")]) == 1
    assert len([p for p in cache.iterdir() if p.name.startswith("roadster-")]) == 1


def test_publish_uses_the_winner_of_a_race_and_never_a_half_made_folder(tmp_path):
    """``library.publish``: a competitor that finishes while we are still making the folder
    wins, and we use its folder and discard ours; a make that fails leaves nothing behind, so a
    folder that exists is always complete."""
    from slipguard.bindings.library import publish

    target = tmp_path / "item"

    def ours(tmp):
        (tmp / "who").write_text("ours")
        publish(target, lambda other: (other / "who").write_text("theirs"))  # finishes first

    assert publish(target, ours).samefile(target)
    assert (target / "who").read_text() == "theirs"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["item"]

    def broken(tmp):
        (tmp / "half").write_text("x")
        raise OSError("disk full")

    with pytest.raises(OSError, match="disk full"):
        publish(tmp_path / "other", broken)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["item"]
    assert publish(target, broken).samefile(target)  # exists: complete, not made again
