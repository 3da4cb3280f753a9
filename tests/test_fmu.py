"""The filter as an FMI 2.0 co-simulation FMU (slipguard.fmu, `slipguard fmu`, `make fmu`).

FMPy validates each FMU and steps it the way a host at the control period does: set the inputs
at t, read the outputs (direct feedthrough: the filter's answer to those inputs), doStep. The
answers must be `SafetyFilter.step`'s (and `ScheduledFilter.step`'s) bit for bit: the same C,
compiled on this machine with the extension's flags. The default filters are the backup
variant's, whose C `info.active` is 0, 1 or 2 (ACTIVE_RECOVERY): the FMU's Booleans `active`
(!= 0) and `recovery` (== 2) carry it. The one-step filter's (vehicles/marty-bounded.toml) are
checked too.
"""
from __future__ import annotations

import shlex
import shutil
import subprocess
import zipfile
from pathlib import Path

import numpy as np
import pytest
from conftest import random_states

import slipguard
from slipguard import cli, fmu
from slipguard.codegen.status import FILTERED, Status
from slipguard.replay import filter_log, read_log
from slipguard.vehicles.config import BOUNDED_VEHICLE, GENERATED_DIR, REPO_ROOT

fmpy = pytest.importorskip("fmpy")
from fmpy.fmi2 import FMU2Slave  # noqa: E402
from fmpy.validation import validate_fmu  # noqa: E402

# every test here runs codegen or compiles C: the slow tier (make test, not test-quick)
pytestmark = pytest.mark.slow

DRIVE = REPO_ROOT / "examples" / "ecu" / "drive.csv"
REAL_OUT = ("delta_dot", "tau_dot", "h", "slack", "blend")
BOOL_OUT = ("active", "clipped", "recovery")


def bits(a) -> np.ndarray:
    """The bit patterns of float64 values (NaN and signed zeros compared exactly)."""
    return np.ascontiguousarray(a, dtype=np.float64).view(np.uint64)


class Host:
    """An FMPy co-simulation host stepping one FMU at the filter's control period."""

    def __init__(self, path: Path, folder: Path):
        self.md = fmpy.read_model_description(str(path))
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.inputs = [v.name for v in self.md.modelVariables if v.causality == "input"]
        unzipped = fmpy.extract(str(path), unzipdir=str(folder))
        self.slave = FMU2Slave(guid=self.md.guid, unzipDirectory=unzipped,
                               modelIdentifier=self.md.coSimulation.modelIdentifier,
                               instanceName=path.stem)
        self.slave.instantiate()
        self.slave.setupExperiment(startTime=0.0)
        self.slave.enterInitializationMode()
        self.slave.exitInitializationMode()
        self.dt = float(self.md.defaultExperiment.stepSize)
        self.t = 0.0
        self.integers = [n for n in ("status", "schedule_status") if n in self.vr]

    def set(self, values: dict[str, float]) -> None:
        self.slave.setReal([self.vr[n] for n in values], [float(v) for v in values.values()])

    def outputs(self) -> dict:
        out = dict(zip(REAL_OUT, self.slave.getReal([self.vr[n] for n in REAL_OUT])))
        out.update(zip(self.integers, self.slave.getInteger([self.vr[n] for n in
                                                             self.integers])))
        out.update(zip(BOOL_OUT, self.slave.getBoolean([self.vr[n] for n in BOOL_OUT])))
        return out

    def step(self, x, u, mu=None) -> dict:
        """Inputs at t, the outputs at t, then one communication step."""
        values = dict(zip(self.inputs[:7], [*x, *u]))
        if mu is not None:
            values["mu"] = mu
        self.set(values)
        out = self.outputs()
        self.slave.doStep(currentCommunicationPoint=self.t, communicationStepSize=self.dt)
        self.t += self.dt
        return out

    def close(self) -> None:
        self.slave.terminate()
        self.slave.freeInstance()


@pytest.fixture(scope="module")
def built(tmp_path_factory) -> dict[str, Path]:
    out = tmp_path_factory.mktemp("fmu")
    return {kind: fmu.build_fmu(kind, out_dir=out) for kind in ("fixed", "scheduled")}


@pytest.fixture(scope="module")
def hosts(built, tmp_path_factory):
    made = {kind: Host(path, tmp_path_factory.mktemp(f"unzip-{kind}"))
            for kind, path in built.items()}
    yield made
    for host in made.values():
        host.close()


def reference(f, x, u, mu=None) -> dict:
    u_out, info = f.step(x, u) if mu is None else f.step(x, u, mu=mu)
    ref = {"delta_dot": u_out[0], "tau_dot": u_out[1], "h": info.h, "slack": info.slack,
           "blend": info.blend,
           "status": int(info.status), "active": bool(info.active),
           "clipped": bool(info.clipped), "recovery": bool(info.recovery)}
    if mu is not None:
        ref["schedule_status"] = int(info.schedule_status)
    return ref


def assert_same(got: dict, ref: dict, where: str) -> None:
    reals = [k for k in ref if k in REAL_OUT]
    assert np.array_equal(bits([got[k] for k in reals]),  # exact: same-machine
                          bits([ref[k] for k in reals])), (where, got, ref)
    flags = [k for k in ref if k not in REAL_OUT]  # statuses and booleans
    assert [got[k] for k in flags] == [ref[k] for k in flags], (where, got, ref)  # exact: integer


def test_fmpy_validates(built):
    for path in built.values():
        assert validate_fmu(str(path)) == [], path


@pytest.mark.parametrize("kind, ident, filter_c", [
    ("fixed", "marty", "slipguard_filter"), ("scheduled", "marty_sched", "slipguard_sched_filter")])
def test_contents_and_variables(built, kind, ident, filter_c):
    path = built[kind]
    assert path.name == f"{ident}.fmu"
    with zipfile.ZipFile(path) as zf:
        names = set(zf.namelist())
        assert names == {"modelDescription.xml", f"binaries/linux64/{ident}.so",
                         f"sources/{filter_c}.c", f"sources/{filter_c}.h",
                         "sources/slipguard_fmu.c",
                         *(f"sources/{h}" for h in fmu.FMI_HEADERS)}
        # the filter's sources are the committed ones, untouched
        for ext in (".c", ".h"):
            committed = (GENERATED_DIR / f"{filter_c}{ext}").read_bytes()
            assert zf.read(f"sources/{filter_c}{ext}") == committed  # exact: codegen-text
    md = fmpy.read_model_description(str(path), validate=True)
    assert md.fmiVersion == "2.0"  # exact: codegen-text
    assert md.coSimulation.modelIdentifier == ident  # exact: codegen-text
    assert md.modelExchange is None
    sources = md.buildConfigurations[0].sourceFileSets[0].sourceFiles  # <SourceFiles>
    assert sources == [f"{filter_c}.c", "slipguard_fmu.c"]
    got = {v.name: (v.causality, v.type, v.unit) for v in md.modelVariables}
    want = {"r": ("input", "Real", "rad/s"), "beta": ("input", "Real", "rad"),
            "V": ("input", "Real", "m/s"), "delta": ("input", "Real", "rad"),
            "tau": ("input", "Real", "N.m"), "delta_dot_des": ("input", "Real", "rad/s"),
            "tau_dot_des": ("input", "Real", "N.m/s"),
            "delta_dot": ("output", "Real", "rad/s"), "tau_dot": ("output", "Real", "N.m/s"),
            # the look-ahead method's slack: L_f h_b + L_g h_b u + alpha h_b + eps >= 0, in 1/s
            "h": ("output", "Real", None), "slack": ("output", "Real", "1/s"),
            "blend": ("output", "Real", None),
            "active": ("output", "Boolean", None), "clipped": ("output", "Boolean", None),
            "recovery": ("output", "Boolean", None), "status": ("output", "Integer", None)}
    if kind == "scheduled":
        want |= {"mu": ("input", "Real", None), "schedule_status": ("output", "Integer", None)}
    assert got == want  # exact: codegen-text (names, causalities, types, units)
    # direct feedthrough: every output depends on every input
    inputs = {i + 1 for i, v in enumerate(md.modelVariables) if v.causality == "input"}
    assert len(md.outputs) == len(want) - len(inputs)
    for unknown in md.outputs:
        deps = {md.modelVariables.index(d) + 1 for d in unknown.dependencies}
        assert deps == inputs  # exact: integer (indices)


def _requests(rng, n: int) -> np.ndarray:
    return np.column_stack([rng.uniform(-4.0, 4.0, n), rng.uniform(-30000.0, 30000.0, n)])


def test_random_states_bit_identical_to_safety_filter(hosts, default_filter):
    rng = np.random.default_rng(20261215)
    X, U = random_states(rng, 300, default_filter), _requests(rng, 300)
    host = hosts["fixed"]
    statuses, actives = set(), set()
    for i, (x, u) in enumerate(zip(X, U)):
        ref = reference(default_filter, x, u)
        got = host.step(x, u)
        assert_same(got, ref, f"row {i}")
        statuses.add(ref["status"])
        actives.add(c_active(got))
    assert Status.OK in statuses  # the draw exercises the filter, not only its refusals
    assert actives == {0, 1, 2}  # exact: integer (inactive, active and recovery all drawn)


def test_random_states_bit_identical_to_scheduled_filter(hosts):
    g = slipguard.ScheduledFilter()
    rng = np.random.default_rng(7)
    X, U = random_states(rng, 300, g), _requests(rng, 300)
    mus = rng.uniform(0.15, 1.05, 300)  # a few outside the fitted 0.2-1.0
    host = hosts["scheduled"]
    for i, (x, u, mu) in enumerate(zip(X, U, mus)):
        assert_same(host.step(x, u, mu), reference(g, x, u, mu), f"row {i}")


def c_active(out: dict) -> int:
    """C's info.active from the FMU's Booleans: ACTIVE_RECOVERY (2) if recovery, else 0 or 1."""
    assert out["active"] or not out["recovery"], out  # recovery is active
    return 2 if out["recovery"] else int(out["active"])


def test_drive_log_bit_identical_to_replay(built, default_filter, tmp_path):
    """The ECU's drive log through the FMU: the commands of `slipguard replay`, its active
    column (0, 1, 2 = recovery) included."""
    data = read_log(DRIVE)
    replay = filter_log(default_filter, data)
    assert set(np.unique(replay[:, 7])) == {0.0, 1.0, 2.0}  # exact: integer (all three occur)
    host = Host(built["fixed"], tmp_path)
    try:
        outs = [host.step(row[1:6], row[6:8]) for row in data]
    finally:
        host.close()
    u = np.array([[o["delta_dot"], o["tau_dot"]] for o in outs])
    status = np.array([o["status"] for o in outs])
    judged = np.isin(status, [int(s) for s in FILTERED])
    dt = default_filter.dt
    commands = np.column_stack([
        data[:, 0], u, np.where(judged, data[:, 4] + u[:, 0] * dt, data[:, 4]),
        np.where(judged, data[:, 5] + u[:, 1] * dt, data[:, 5]), status,
        [o["h"] for o in outs], [c_active(o) for o in outs]])
    assert host.dt == dt
    assert np.array_equal(bits(commands), bits(replay))  # exact: same-machine


@pytest.fixture(scope="module")
def built_bounded(tmp_path_factory) -> dict[str, Path]:
    """The one-step ECBF filter's FMUs (vehicles/marty-bounded.toml: its committed builds)."""
    out = tmp_path_factory.mktemp("fmu-bounded")
    return {kind: fmu.build_fmu(kind, BOUNDED_VEHICLE, out_dir=out) for kind in fmu.KINDS}


@pytest.mark.parametrize("kind, ident, prefix", [
    ("fixed", "marty_bounded", "slipguard_bounded_"),
    ("scheduled", "marty_bounded_sched", "slipguard_bounded_sched_"),
    ("friction-aware", "marty_bounded_fa", "slipguard_bounded_fa_")])
def test_bounded_vehicle_uses_its_committed_builds(built_bounded, kind, ident, prefix):
    """--vehicle vehicles/marty-bounded.toml wraps the committed slipguard_bounded_* files
    untouched; its variant has no recovery policy (recovery a constant false) and its slack
    is in 1/s2 (the ECBF constraint on L_f^2 h)."""
    path = built_bounded[kind]
    assert path.name == f"{ident}.fmu"
    assert validate_fmu(str(path)) == []
    with zipfile.ZipFile(path) as zf:
        glue = zf.read("sources/slipguard_fmu.c").decode()
        for ext in (".c", ".h"):
            committed = (GENERATED_DIR / f"{prefix}filter{ext}").read_bytes()
            assert zf.read(f"sources/{prefix}filter{ext}") == committed  # exact: codegen-text
    assert "ACTIVE_RECOVERY" not in glue and "= fmi2False; /* no recovery */" in glue
    md = fmpy.read_model_description(str(path))
    units = {v.name: v.unit for v in md.modelVariables}
    assert units["slack"] == "1/s2"  # exact: codegen-text
    assert md.coSimulation.modelIdentifier == ident  # exact: codegen-text


def test_bounded_fmus_bit_identical_to_their_filters(built_bounded, tmp_path):
    """The bounded FMUs answer as SafetyFilter.bounded() and ScheduledFilter.bounded() do on
    random states, and FrictionAwareFilter.bounded() on the drive log; never recovery."""
    f, g, fa = (slipguard.SafetyFilter.bounded(), slipguard.ScheduledFilter.bounded(),
                slipguard.FrictionAwareFilter.bounded())
    assert (f.variant, g.variant) == ("bounded",) * 2  # exact: codegen-text
    assert fa.prefix == "slipguard_bounded_fa_"  # exact: codegen-text
    rng = np.random.default_rng(11)
    X, U = random_states(rng, 200, f), _requests(rng, 200)
    mus = rng.uniform(0.15, 1.05, 200)
    hosts = {k: Host(built_bounded[k], tmp_path / k) for k in built_bounded}
    actives = set()
    try:
        for i, (x, u, mu) in enumerate(zip(X, U, mus)):
            got = hosts["fixed"].step(x, u)
            assert_same(got, reference(f, x, u), f"fixed row {i}")
            assert_same(hosts["scheduled"].step(x, u, mu), reference(g, x, u, mu),
                        f"scheduled row {i}")
            actives.add(c_active(got))
        for i, row in enumerate(read_log(DRIVE)[:600]):
            x, u = row[1:6], row[6:8]
            got = hosts["friction-aware"].step(x, u)
            assert_same(got, reference(fa, x, u), f"friction-aware row {i}")
    finally:
        for host in hosts.values():
            host.close()
    assert actives == {0, 1}  # exact: integer (both drawn, no recovery: no policy)


def test_cli_fmu_of_another_vehicle_file(tmp_path, capsys):
    assert cli.main(["fmu", "--filter", "scheduled", "--vehicle", str(BOUNDED_VEHICLE),
                     "--out", str(tmp_path)]) == 0
    assert (tmp_path / "marty_bounded_sched.fmu").exists()
    assert "marty_bounded_sched.fmu" in capsys.readouterr().out


def test_backup_headers_must_define_the_recovery_value(tmp_path):
    """A look-ahead filter's recovery output reads <PREFIX>ACTIVE_RECOVERY: a header
    without it is refused, not wrapped with a recovery that is never true."""
    for ext in (".c", ".h"):
        text = (GENERATED_DIR / f"slipguard_filter{ext}").read_text()
        if ext == ".h":
            text = text.replace("#define SLIPGUARD_ACTIVE_RECOVERY", "#define SLIPGUARD_GONE")
        (tmp_path / f"slipguard_filter{ext}").write_text(text)
    record = {**fmu._read_record(GENERATED_DIR / "slipguard_filter.c")}
    src = fmu.FilterSources(tmp_path / "slipguard_filter.c", tmp_path / "slipguard_filter.h",
                            record)
    with pytest.raises(fmu.FmuError, match="SLIPGUARD_ACTIVE_RECOVERY"):
        fmu.build_fmu("fixed", out_dir=tmp_path / "out", sources=src)


BAD = [  # (what, x, u_des, status)
    ("NaN state", [np.nan, 0.0, 7.0, 0.0, 300.0], [0.5, 100.0], Status.ERR_STATE_NONFINITE),
    ("Inf state", [0.1, 0.0, np.inf, 0.0, 300.0], [0.5, 100.0], Status.ERR_STATE_NONFINITE),
    ("slow", [0.1, 0.0, 0.5, 0.0, 300.0], [0.5, 100.0], Status.ERR_SPEED_LOW),
    ("sideslip", [0.1, 1.6, 7.0, 0.0, 300.0], [0.5, 100.0], Status.ERR_SIDESLIP_RANGE),
    ("fast", [0.1, 0.0, 99.0, 0.0, 300.0], [0.5, 100.0], Status.ERR_STATE_RANGE),
    ("NaN request", [0.44, -0.44, 7.0, -0.3, 364.0], [np.nan, 3000.0],
     Status.ERR_REQUEST_NONFINITE),
    ("huge request", [0.44, -0.44, 7.0, -0.3, 364.0], [50.0, -1e9], Status.ERR_REQUEST_RANGE),
]


@pytest.mark.parametrize("what, x, u, status", BAD, ids=[b[0] for b in BAD])
def test_bad_input_as_in_c(hosts, default_filter, what, x, u, status):
    got = hosts["fixed"].step(x, u)
    assert got["status"] == status, what
    assert np.isfinite([got[k] for k in REAL_OUT]).all(), got
    assert_same(got, reference(default_filter, np.array(x), np.array(u)), what)


@pytest.mark.parametrize("mu", [np.nan, 0.05, 3.0])
def test_bad_friction_as_in_c(hosts, mu):
    g = slipguard.ScheduledFilter()
    x, u = np.array([0.44, -0.44, 7.0, -0.3, 364.0]), np.array([0.5, 3000.0])
    got = hosts["scheduled"].step(x, u, mu)
    assert got["schedule_status"] == Status.ERR_SCHEDULE_RANGE
    assert np.isfinite([got[k] for k in REAL_OUT]).all(), got
    assert_same(got, reference(g, x, u, mu), f"mu={mu}")


def test_direct_feedthrough_no_step_needed(hosts, default_filter):
    """Outputs read right after setting inputs answer those inputs, before any doStep, and
    every change of an input shows at once."""
    host = hosts["fixed"]
    x, u = np.array([0.44, -0.44, 7.0, -0.30, 364.0]), np.array([0.5, 3000.0])
    host.set(dict(zip(host.inputs, [*x, *u])))
    assert_same(host.outputs(), reference(default_filter, x, u), "set")
    assert_same(host.outputs(), reference(default_filter, x, u), "read twice")
    x2 = x.copy()
    x2[1] = -0.7  # deeper in the slide: the barrier acts
    host.set({"beta": x2[1]})
    ref = reference(default_filter, x2, u)
    assert ref["active"]
    assert_same(host.outputs(), ref, "one input changed")


def test_setting_an_output_is_refused(hosts):
    host = hosts["fixed"]
    with pytest.raises(Exception):
        host.slave.setReal([host.vr["delta_dot"]], [1.0])


def test_glue_is_strict_c99(built, tmp_path):
    """The FMU's sources rebuild on their own under the C harness's strictest flags (and with
    clang when it is there): what an integrator's target build needs."""
    with zipfile.ZipFile(built["scheduled"]) as zf:
        zf.extractall(tmp_path)
    strict = ["-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-Wconversion", "-Wshadow",
              "-ffp-contract=off", "-O2", "-fPIC", "-shared"]
    for cc in [c for c in ("gcc", "clang") if shutil.which(c)]:
        cmd = [cc, *strict, "-Isources", *sorted(str(p.relative_to(tmp_path)) for p in
                                                  (tmp_path / "sources").glob("*.c")),
               "-o", f"rebuilt-{cc}.so", "-lm"]
        done = subprocess.run(cmd, cwd=tmp_path, capture_output=True, text=True)
        assert done.returncode == 0, (shlex.join(cmd), done.stderr)


def test_binary_built_with_the_extensions_flags():
    from slipguard.bindings.build_ffi import COMPILE_ARGS  # the flags the bit-equality needs

    flags = fmu.compile_flags()
    assert all(a in flags for a in COMPILE_ARGS)
    assert {"-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic"} <= set(flags)


@pytest.mark.slow
def test_reproducible(built, tmp_path):
    """The same inputs give the same FMU, byte for byte (GUID included)."""
    again = fmu.build_fmu("fixed", out_dir=tmp_path)
    assert again.read_bytes() == built["fixed"].read_bytes()


def test_cli_writes_the_fmu(tmp_path, capsys):
    """The command's default is the friction-aware FMU (the build the campaigns say to use);
    --filter fixed the stateless one."""
    assert cli.main(["fmu", "--out", str(tmp_path)]) == 0
    assert (tmp_path / "marty_fa.fmu").exists() and "marty_fa.fmu" in capsys.readouterr().out
    assert cli.main(["fmu", "--filter", "fixed", "--out", str(tmp_path)]) == 0
    assert (tmp_path / "marty.fmu").exists()


STAND_IN_H = """#ifndef SLIPGUARD_FA_FILTER_H
#define SLIPGUARD_FA_FILTER_H
typedef double slipguard_fa_real;
typedef struct slipguard_fa_state { long steps; } slipguard_fa_state;
typedef struct slipguard_fa_info {
  slipguard_fa_real h, slack, blend, mu_hat, mu_sigma, mu_used;
  int active, clipped, status, schedule_status, est_status;
} slipguard_fa_info;
int slipguard_fa_init(slipguard_fa_state *s, slipguard_fa_real mu0);
int slipguard_fa_step(slipguard_fa_state *s, const slipguard_fa_real x[5],
                      const slipguard_fa_real u_des[2], long tick, slipguard_fa_real u_out[2],
                      slipguard_fa_info *info);
#endif
"""
STAND_IN_C = """#include "slipguard_fa_filter.h"
int slipguard_fa_init(slipguard_fa_state *s, slipguard_fa_real mu0) {
  s->steps = 0;
  return mu0 > 0.0 ? 0 : 1;
}
int slipguard_fa_step(slipguard_fa_state *s, const slipguard_fa_real x[5],
                      const slipguard_fa_real u_des[2], long tick, slipguard_fa_real u_out[2],
                      slipguard_fa_info *info) {
  s->steps += 1; /* the estimator's state: how often it advanced */
  u_out[0] = u_des[0];
  u_out[1] = u_des[1];
  info->h = x[0];
  info->slack = 0.0;
  info->blend = 0.0;
  info->mu_hat = (slipguard_fa_real)s->steps;
  info->mu_sigma = (slipguard_fa_real)tick;
  info->mu_used = 0.3;
  info->active = info->clipped = info->status = info->schedule_status = info->est_status = 0;
  return 0;
}
"""


def test_a_filter_with_state_advances_once_per_step(tmp_path):
    """The friction-aware kind's machinery on a stand-in with its API (slipguard_fa_init/
    fa_step, a caller-owned state, the tick): reading the outputs any number of times runs the
    step on a copy; only fmi2DoStep moves the state and the tick on."""
    (tmp_path / "slipguard_fa_filter.h").write_text(STAND_IN_H)
    (tmp_path / "slipguard_fa_filter.c").write_text(STAND_IN_C)
    src = fmu.FilterSources(tmp_path / "slipguard_fa_filter.c",
                            tmp_path / "slipguard_fa_filter.h",
                            {"prefix": "slipguard_fa_", "name": "standin", "dt": 0.005})
    path = fmu.build_fmu("friction-aware", out_dir=tmp_path / "out", sources=src)
    assert path.name == "standin_fa.fmu"
    assert validate_fmu(str(path)) == []
    host = Host(path, tmp_path / "unzipped")
    vr = [host.vr[n] for n in ("mu_hat", "mu_sigma", "mu_used")]
    try:
        seen = []
        for _ in range(3):
            host.set({"r": 0.25, "delta_dot_des": 0.5})
            seen += [host.slave.getReal(vr)[:2], host.slave.getReal(vr)[:2]]
            host.slave.doStep(currentCommunicationPoint=host.t, communicationStepSize=host.dt)
            host.t += host.dt
        seen.append(host.slave.getReal(vr)[:2])  # after a step, no new inputs: the next answer
        host.slave.reset()
        seen.append(host.slave.getReal(vr)[:2])  # reset: the state and the tick start again
    finally:
        host.close()
    want = [[1, 1], [1, 1], [2, 2], [2, 2], [3, 3], [3, 3], [4, 4], [1, 1]]  # (advances, tick)
    assert seen == want  # exact: integer


FA_OUT = ("mu_hat", "mu_sigma", "mu_used")


def test_friction_aware_fmu_on_the_drive_log(tmp_path):
    """The friction-aware FMU validates, carries the estimator's and the scheduled filter's
    sources, and on the drive log answers as FrictionAwareFilter.step does, bit for bit, its
    estimator advancing once per doStep (the outputs read twice per step)."""
    fa_cls = getattr(slipguard, "FrictionAwareFilter", None)
    path = fmu.build_fmu("friction-aware", out_dir=tmp_path)
    assert path.name == "marty_fa.fmu"
    assert validate_fmu(str(path)) == []
    with zipfile.ZipFile(path) as zf:
        names = set(zf.namelist())
    assert {f"sources/slipguard_{k}_filter.{e}" for k in ("fa", "est", "sched")
            for e in ("c", "h")} <= names
    host = Host(path, tmp_path / "unzipped")
    assert set(FA_OUT) <= set(host.vr)
    if fa_cls is None:
        host.close()
        pytest.skip("slipguard.FrictionAwareFilter not there yet")
    ref_filter = fa_cls()
    data = read_log(DRIVE)[:1500]
    vr = [host.vr[n] for n in FA_OUT]
    ints = [host.vr[n] for n in ("schedule_status", "est_status")]
    try:
        for i, row in enumerate(data):
            x, u = row[1:6], row[6:8]
            host.set(dict(zip(host.inputs, [*x, *u])))
            first = host.outputs(), host.slave.getReal(vr), host.slave.getInteger(ints)
            got = host.outputs(), host.slave.getReal(vr), host.slave.getInteger(ints)
            assert np.array_equal(bits(first[1]), bits(got[1]))  # exact: same-machine
            host.slave.doStep(currentCommunicationPoint=host.t, communicationStepSize=host.dt)
            host.t += host.dt
            u_ref, info = ref_filter.step(x, u)
            ref = {"delta_dot": u_ref[0], "tau_dot": u_ref[1], "h": info.h,
                   "slack": info.slack, "status": int(info.status),
                   "active": bool(info.active), "clipped": bool(info.clipped),
                   "recovery": bool(info.recovery)}
            assert_same(got[0], ref, f"row {i}")
            assert np.array_equal(bits(got[1]),  # exact: same-machine
                                  bits([getattr(info, n) for n in FA_OUT])), (i, got, info)
            assert got[2] == [int(info.schedule_status), int(info.est_status)]  # exact: integer
    finally:
        host.close()
