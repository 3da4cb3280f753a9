"""The benchmark's machinery is right (never its timings): the fuzz corpus is fuzz.c's, the
default-settings Clarabel is Clarabel's defaults, the reference keeps its tight tolerances, the
C loop answers, and a small run of the bench goes through."""
from __future__ import annotations

import re
import shutil
import subprocess

import clarabel
import numpy as np
import pytest

from slipguard import Status, bench, costs, reference
from slipguard.bindings.build_ffi import COMPILE_ARGS
from slipguard.bindings.library import bounded_prefix
from slipguard.vehicles.config import GENERATED_DIR, REPO_ROOT

needs_valgrind = pytest.mark.skipif(shutil.which("valgrind") is None, reason="no valgrind")


# The builds tests/c/fuzz.c fuzzes: the one-step filter's (its double, float and scheduled
# builds; the default file's look-ahead builds have a harness of their own, fuzz_backup.c)
FUZZ_PREFIX = bounded_prefix()


def _fuzz_statuses(tmp_path, n: int, seed: int) -> dict[str, dict[str, int]]:
    """The status counts ``fuzz N SEED`` prints, per build, from the C harness itself."""
    exe = tmp_path / "fuzz"
    sources = [GENERATED_DIR / f"{FUZZ_PREFIX}{p}filter.c" for p in ("", "f32_", "sched_")]
    subprocess.run(["gcc", *COMPILE_ARGS, f"-I{GENERATED_DIR}", str(REPO_ROOT / "tests/c/fuzz.c"),
                    *map(str, sources), "-lm", "-o", str(exe)], check=True)
    out = subprocess.run([str(exe), str(n), str(seed)], capture_output=True, text=True,
                         check=True).stdout
    found = {}
    for build, prefix in (("double build", FUZZ_PREFIX), ("float build", FUZZ_PREFIX + "f32_")):
        line = re.search(rf"^statuses \({build}\):(.*)$", out, re.M).group(1)
        found[prefix] = {k: int(v) for k, v in re.findall(r"(\w+)=(\d+)", line)}
    return found


@needs_valgrind
@pytest.mark.slow
def test_fuzz_corpus_is_the_fuzz_harness_inputs(tmp_path):
    """Each build's statuses over the corpus are the ones fuzz.c counts over its own inputs
    (statuses of the double and float builds differ, so the inputs are in the same order),
    and the corpus holds the bad-input classes."""
    n, seed = 1000, 1  # every bad-input class is among the first 1000 (asserted below)
    corpus = costs.fuzz_corpus(n, seed)
    assert corpus.shape == (n, 7)
    assert np.isnan(corpus).any() and np.isinf(corpus).any() and (np.abs(corpus) > 1e300).any()
    np.testing.assert_array_equal(corpus, costs.fuzz_corpus(n, seed))  # exact: same-machine (repeatable)
    expected = _fuzz_statuses(tmp_path, n, seed)
    for prefix, counts in expected.items():
        _, status = costs.step_counts(prefix, corpus[:, :5], corpus[:, 5:])
        got = {s.name: int((status == s.value).sum()) for s in Status}
        assert {k: got[k] for k in counts} == counts, prefix
        assert len(counts) and sum(counts.values()) == n  # exact: integer
        assert sum(v > 0 for k, v in counts.items() if k != "OK") >= 4, counts


@needs_valgrind
@pytest.mark.slow
def test_counts_are_per_call_and_match_statuses(default_filter):
    X, U = bench.bench_states(default_filter, 40)
    X[:5, 0] = np.nan  # early exits cost far fewer instructions
    counts, status = costs.step_counts("slipguard_", X, U, chunk=15)  # several callgrind runs
    _, info = default_filter.step_batch(X, U)
    assert len(counts) == 40
    np.testing.assert_array_equal(status, info["status"])
    assert counts[:5].max() < counts[5:].min()


def test_default_settings_are_clarabels_and_the_reference_stays_tight(default_filter):
    ours, theirs = reference.default_settings(), clarabel.DefaultSettings()
    assert not ours.verbose
    for name in ("tol_gap_abs", "tol_gap_rel", "tol_feas", "max_iter", "equilibrate_enable",
                 "static_regularization_constant", "iterative_refinement_reltol"):
        assert getattr(ours, name) == getattr(theirs, name), name  # exact: same-machine
    tight = reference.reference_settings()
    assert tight.tol_gap_abs == tight.tol_gap_rel == tight.tol_feas == reference.TOLERANCE <= 1e-13  # exact: parsed
    x, u = np.array([0.3, 0.2, 8.0, 0.1, 300.0]), np.array([1.0, 1e4])
    problem, _ = reference.clarabel_problem(default_filter, x, u)
    assert problem[-1].tol_feas == reference.TOLERANCE  # the default of clarabel_problem


# |answer at Clarabel's defaults - the reference| / (|reference| + (1 rad/s, 1e3 N m/s)), per
# state, on the 30 states below: the one-step filter's QP within 1e-2 at every state (measured
# worst 3e-5; 4e-3 over 1000 states). The look-ahead filter's QP (w_eps = 1e8) is solved less
# closely at the defaults where its barrier row is far from binding: measured worst 4.9e-2 on
# these 30 (and 0.29 over 1000 states, 1.6 % of them beyond 1e-2; there the C and the reference
# agree, the defaults' answer is the one off); the median 5e-7 on both.
DEFAULTS_CLOSE = {"default": 0.1, "bounded": 1e-2}


@pytest.mark.parametrize("name", ["default", "bounded"])
def test_default_settings_answer_is_close_to_the_reference(name, default_filter, bounded_filter):
    f = default_filter if name == "default" else bounded_filter
    X, U = bench.bench_states(f, 30)
    worst = []
    for x, u in zip(X, U):
        u_ref, slack_ref = reference.solve_clarabel(f, x, u)
        u_d, slack_d, status, iterations = reference.solve_clarabel_default(f, x, u)
        assert status == "Solved" and iterations > 0
        # the same QP, to Clarabel's default 1e-8 gaps: close, not to the tests' 1e-6
        worst.append(np.max(np.abs(u_d - u_ref) / (np.abs(u_ref) + np.array([1.0, 1e3]))))
    assert max(worst) <= DEFAULTS_CLOSE[name], max(worst)
    assert np.median(worst) <= 1e-4


def test_c_loop_answers_per_round(default_filter):
    """Each round a time and the untimed pass's sum of |steering rate|: the double build's as
    the extension computes it on the same states (the same C), the float build's, fed floats,
    close to it (a build that read the doubles as floats would filter other states)."""
    X, U = bench.bench_states(default_filter, 50)
    expected = np.abs(default_filter.step_batch(X, U)[0][:, 0]).sum()
    assert expected > 1.0  # the states command steering, so the sum can tell them apart
    for prefix, rel in (("slipguard_", 1e-12), ("slipguard_f32_", 1e-6)):
        loop = bench.CLoop(X, U, prefix)
        try:
            figures = [loop.round(2) for _ in range(3)]
            checksum = loop.checksum
        finally:
            loop.close()
        assert all(np.isfinite(v) and v > 0 for v in figures)
        assert abs(checksum - expected) <= rel * expected, (prefix, checksum, expected)


def test_two_versions_of_the_generated_files_time_in_one_program(tmp_path, capsys):
    """``studies.time_builds``: a copy of the generated files beside the committed ones, each
    build timed per round, a float build among them."""
    from studies.time_builds import main, time_builds
    copy = tmp_path / "generated"
    shutil.copytree(GENERATED_DIR, copy)
    builds = ["slipguard_bounded_", "slipguard_bounded_f32_"]
    times = time_builds([GENERATED_DIR, copy], builds, states=20, rounds=3)
    assert set(times) == {(folder, b) for folder in (GENERATED_DIR, copy) for b in builds}
    assert all(len(t) == 3 and np.all(np.isfinite(t)) and np.all(t > 0) for t in times.values())
    main([str(GENERATED_DIR), "--prefixes", "slipguard_bounded_f32_", "--states", "10",
          "--rounds", "3"])
    assert "slipguard_bounded_f32_" in capsys.readouterr().out


@needs_valgrind
@pytest.mark.slow
def test_small_run_prints_every_line(capsys):
    medians = bench.run(n=30, rounds=2, c_passes=1, fuzz=200)
    out = capsys.readouterr().out
    # the default (backup) family's lines and the one-step family's beside them
    assert set(medians) == {"C step (C loop)", f"scheduled C step (mu {bench.SCHED_MU})",
                            "f.step (Python)", "f.step_batch per row", bench.CLARABEL_DEFAULT,
                            bench.CLARABEL_TIGHT, bench.FA_LINE, bench.F32_LINE,
                            "one-step C step",
                            f"one-step scheduled (mu {bench.SCHED_MU})",
                            "one-step friction-aware", "Clarabel, default, one-step QP"}
    for prefix in ("slipguard_", "slipguard_f32_", "slipguard_paper_", "slipguard_sched_",
                   "slipguard_fa_", "slipguard_bounded_", "slipguard_bounded_sched_",
                   "slipguard_bounded_fa_"):
        assert re.search(rf"^{prefix}\s+\d+", out, re.M), prefix
    assert "first 200 inputs of the C fuzz harness" in out
    # the float build against the double one, in time and in instructions
    assert re.search(r"^backup: float / double C step \d\.\d{3} \(target <= 0\.85", out, re.M)
    assert re.search(r"^slipguard_: float / double instructions .* \d\.\d{3} \(target", out,
                     re.M)
