#!/usr/bin/env bash
# make ctest: the C-only harness, no Python. For each compiler present (gcc, clang):
#   - strict build of every generated filter and harness:
#       -std=c99 -pedantic      the ECU toolchains' common language, no extensions
#       -Wall -Wextra -Werror   every warning is a failure
#       -Wconversion            no silent narrowing (double->float, float->int)
#       -Wshadow                no name hiding in the emitted code
#       -Wdouble-promotion      no silent float->double in the float build (a soft-FPU cost)
#   - bad-input cases, two filters linked side by side vs alone,
#   - the golden vectors (tests/golden/*.csv) of every committed build and the simulated car
#     (one program linking every generated/*.c),
#   - under AddressSanitizer + UndefinedBehaviorSanitizer: tests/c/fuzz.c (FUZZ_N inputs, each
#     through the one-step filter's double, float and scheduled builds, slipguard_bounded_*),
#     tests/c/fuzz_backup.c (FUZZ_N / 10 inputs through the default vehicle file's look-ahead builds,
#     double, float and scheduled at a random mu: ~100x costlier a step), and tests/c/fuzz_est.c
#     for each family (FUZZ_N steps of the friction estimator's double and float builds; the
#     friction-aware filter on all of them for the one-step family, on FUZZ_N / 10 for the
#     backup's); fuzz_backup.c and fuzz_est.c likewise for the published cars' builds
#     (vehicles/cars/: FUZZ_CARS, the BMW's by default, both under make fuzz).
set -euo pipefail
cd "$(dirname "$0")/../.."
FUZZ_N=${FUZZ_N:-100000}
# the published cars whose builds are fuzzed (make fuzz: both; their golden vectors run for all)
FUZZ_CARS=${FUZZ_CARS:-bmw320i_}
OUT=${CTEST_OUT:-build/ctest}
STRICT="-std=c99 -Wall -Wextra -Werror -pedantic -Wconversion -Wshadow -Wdouble-promotion -ffp-contract=off"
SAN="-fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer"
GEN=generated
JOBS=$(getconf _NPROCESSORS_ONLN 2>/dev/null || echo 2)  # compiles at once
mkdir -p "$OUT"
compilers=()
for cc in gcc clang; do command -v "$cc" >/dev/null && compilers+=("$cc"); done
command -v clang >/dev/null || echo "ctest: clang not installed, gcc only (make tools installs it)"
# objects DIR FLAGS... < lines "SOURCE [NAME [DEFINES...]]": each SOURCE compiled to DIR/NAME.o
# (NAME defaults to its base name) with FLAGS and its DEFINES, one compile per core; fails when
# any compile does
objects() {
  local dir=$1
  shift
  CTEST_FLAGS="$*" xargs -P "$JOBS" -L1 sh -c \
    'src=$1; name=${2:-$(basename "${src%.c}")}; shift; [ $# -gt 0 ] && shift
     exec $CTEST_FLAGS "$@" -c "$src" -o "$0/$name.o"' "$dir"
}
run_san() {
  ASAN_OPTIONS=detect_leaks=0:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 "$@"
}
for cc in "${compilers[@]}"; do
  o="$OUT/$cc"
  san="$o/san"
  mkdir -p "$o" "$san"
  # every generated file (each filter build and the car)
  printf '%s\n' "$GEN"/*.c | objects "$o" $cc $STRICT -O2 -I"$GEN"
  $cc $STRICT -O2 -I"$GEN" tests/c/bad_input.c "$o/slipguard_filter.o" -lm -o "$o/bad_input"
  "$o/bad_input" | sed "s/^/ctest [$cc] bad_input: /"
  for which in default paper both; do
    case $which in
      default) defs="-DWITH_DEFAULT"; objs="$o/slipguard_filter.o" ;;
      paper) defs="-DWITH_PAPER"; objs="$o/slipguard_paper_filter.o" ;;
      both) defs="-DWITH_DEFAULT -DWITH_PAPER"; objs="$o/slipguard_filter.o $o/slipguard_paper_filter.o" ;;
    esac
    $cc $STRICT -O2 -I"$GEN" $defs tests/c/two_filters.c $objs -lm -o "$o/two_$which"
    "$o/two_$which" > "$o/two_$which.txt"
  done
  grep '^default' "$o/two_both.txt" | cmp -s - "$o/two_default.txt"
  grep '^paper' "$o/two_both.txt" | cmp -s - "$o/two_paper.txt"
  echo "ctest [$cc] two filters: linked together, each answers as alone ($(wc -l < "$o/two_both.txt") answers)"
  # every build and the car in one program (the strict objects above): the golden vectors of each
  objs=()
  for src in "$GEN"/*.c; do objs+=("$o/$(basename "${src%.c}").o"); done
  $cc $STRICT -O2 -I"$GEN" tests/c/golden.c "${objs[@]}" -lm -o "$o/golden"
  for vectors in tests/golden/*.csv; do
    "$o/golden" "$vectors" | sed "s/^/ctest [$cc] /"
  done
  # the fuzzed builds and the harnesses under the sanitizers
  fuzzed="bounded_ bounded_f32_ bounded_sched_ bounded_est_ bounded_f32_est_ bounded_fa_ \
          _ f32_ sched_ est_ f32_est_ fa_"
  { for b in $fuzzed; do echo "$GEN/slipguard_${b#_}filter.c"; done
    echo "tests/c/fuzz.c"; echo "tests/c/fuzz_backup.c"
    echo "tests/c/fuzz_est.c fuzz_est_slipguard_"
    echo "tests/c/fuzz_est.c fuzz_est_slipguard_bounded_ -DFUZZ_BOUNDED"
    for car in $FUZZ_CARS; do
      for b in _ sched_ est_ fa_; do echo "$GEN/${car}${b#_}filter.c"; done
      case $car in  # (no trailing blank on a line: xargs -L1 would join it to the next)
        bmw320i_) echo "tests/c/fuzz_backup.c fuzz_backup_$car -DFUZZ_CAR_BMW"
                  echo "tests/c/fuzz_est.c fuzz_est_$car -DFUZZ_CAR_BMW" ;;
        escort_) echo "tests/c/fuzz_backup.c fuzz_backup_$car -DFUZZ_CAR_ESCORT"
                 echo "tests/c/fuzz_est.c fuzz_est_$car -DFUZZ_CAR_ESCORT" ;;
        *) echo "ctest: no fuzz harness for the car $car" >&2; exit 1 ;;
      esac
    done
  } | objects "$san" $cc $STRICT -O1 -g $SAN -I"$GEN"
  link() { local exe=$1; shift; $cc $SAN "$@" -lm -o "$san/$exe"; }
  # the one-step filter's builds: FUZZ_N inputs
  link fuzz "$san/fuzz.o" "$san/slipguard_bounded_filter.o" "$san/slipguard_bounded_f32_filter.o" \
    "$san/slipguard_bounded_sched_filter.o"
  run_san "$san/fuzz" "$FUZZ_N" 1 | sed "s/^/ctest [$cc] asan+ubsan /"
  # the default's look-ahead builds (a 30-stage rollout per step): a tenth of the inputs
  link fuzz_backup "$san/fuzz_backup.o" "$san/slipguard_filter.o" "$san/slipguard_f32_filter.o" \
    "$san/slipguard_sched_filter.o"
  run_san "$san/fuzz_backup" "$((FUZZ_N / 10))" 1 | sed "s/^/ctest [$cc] asan+ubsan /"
  # the friction estimators (double, float) and the friction-aware filter of each family:
  # FUZZ_N steps (the backup's friction-aware filter on the first tenth of them)
  for family in slipguard_bounded_ slipguard_; do
    n_fa=$FUZZ_N
    [ "$family" = slipguard_bounded_ ] || n_fa=$((FUZZ_N / 10))
    link "fuzz_est_$family" "$san/fuzz_est_$family.o" "$san/${family}est_filter.o" \
      "$san/${family}f32_est_filter.o" "$san/${family}fa_filter.o" "$san/${family}sched_filter.o"
    run_san "$san/fuzz_est_$family" "$FUZZ_N" 1 "$n_fa" | sed "s/^/ctest [$cc] asan+ubsan /"
  done
  # the published cars' builds (vehicles/cars/; FUZZ_CARS of them): fixed and scheduled on
  # FUZZ_N / 10 inputs, the estimator on FUZZ_N steps and the friction-aware filter on the first
  # tenth of them
  for car in $FUZZ_CARS; do
    link "fuzz_backup_$car" "$san/fuzz_backup_$car.o" "$san/${car}filter.o" \
      "$san/${car}sched_filter.o"
    run_san "$san/fuzz_backup_$car" "$((FUZZ_N / 10))" 1 | sed "s/^/ctest [$cc] asan+ubsan /"
    link "fuzz_est_$car" "$san/fuzz_est_$car.o" "$san/${car}est_filter.o" "$san/${car}fa_filter.o" \
      "$san/${car}sched_filter.o"
    run_san "$san/fuzz_est_$car" "$FUZZ_N" 1 "$((FUZZ_N / 10))" | sed "s/^/ctest [$cc] asan+ubsan /"
  done
done
echo "ctest: ${#compilers[@]} compiler(s) (${compilers[*]}): all passed"
