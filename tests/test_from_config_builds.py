"""Every filter class builds its own kind from a vehicle file: ``ScheduledFilter.from_config``
the scheduled build (not the fixed prefix), refused for a file that asks for none."""
import numpy as np
import pytest

from slipguard import SafetyFilter, ScheduledFilter
from slipguard.vehicles.config import envelope_path_for, write_vehicle_variant

# Same generated C under another prefix, compiled with the same flags: the outputs agree to
# rounding (1e-12 relative; in practice they are the same bits).
RTOL = 1e-12


@pytest.mark.slow
def test_scheduled_from_config_is_the_scheduled_build(tmp_path):
    path = write_vehicle_variant(tmp_path / "copied.toml", "copied_", scheduled=True)
    g = ScheduledFilter.from_config(path, envelope_path=envelope_path_for("marty"),
                                    cache=tmp_path / "cache")
    assert g.prefix == "copied_sched_" and g.variant == "backup"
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
