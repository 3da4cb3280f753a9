#!/usr/bin/env bash
# make ctest: the C-only harness, no Python. For each compiler present (gcc, clang):
#   - strict build of every generated filter and harness:
#       -std=c99 -pedantic      the ECU toolchains' common language, no extensions
#       -Wall -Wextra -Werror   every warning is a failure
#       -Wconversion            no silent narrowing (double->float, float->int)
#       -Wshadow                no name hiding in the emitted code
#       -Wdouble-promotion      no silent float->double in the float build (a soft-FPU cost)
#   - bad-input cases, two filters linked side by side vs alone,
#   - the golden vectors (tests/golden/*.csv) of every committed filter and the simulated car,
#   - the fuzz harness under AddressSanitizer + UndefinedBehaviorSanitizer (FUZZ_N inputs, each
#     through the default, float and scheduled filters), and tests/c/fuzz_est.c (FUZZ_N steps of
#     the friction estimator's double and float builds and the friction-aware filter).
set -euo pipefail
cd "$(dirname "$0")/../.."
FUZZ_N=${FUZZ_N:-100000}
OUT=${CTEST_OUT:-build/ctest}
STRICT="-std=c99 -Wall -Wextra -Werror -pedantic -Wconversion -Wshadow -Wdouble-promotion -ffp-contract=off"
SAN="-fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer"
GEN=generated
mkdir -p "$OUT"
compilers=()
for cc in gcc clang; do command -v "$cc" >/dev/null && compilers+=("$cc"); done
command -v clang >/dev/null || echo "ctest: clang not installed, gcc only (make tools installs it)"
for cc in "${compilers[@]}"; do
  o="$OUT/$cc"
  mkdir -p "$o"
  for src in "$GEN"/*filter.c; do
    $cc $STRICT -O2 -I"$GEN" -c "$src" -o "$o/$(basename "${src%.c}").o"
  done
  $cc $STRICT -O2 -I"$GEN" tests/c/bad_input.c "$GEN/slipguard_filter.c" -lm -o "$o/bad_input"
  "$o/bad_input" | sed "s/^/ctest [$cc] bad_input: /"
  for which in default paper both; do
    case $which in
      default) defs="-DWITH_DEFAULT"; srcs="$GEN/slipguard_filter.c" ;;
      paper) defs="-DWITH_PAPER"; srcs="$GEN/slipguard_paper_filter.c" ;;
      both) defs="-DWITH_DEFAULT -DWITH_PAPER"; srcs="$GEN/slipguard_filter.c $GEN/slipguard_paper_filter.c" ;;
    esac
    $cc $STRICT -O2 -I"$GEN" $defs tests/c/two_filters.c $srcs -lm -o "$o/two_$which"
    "$o/two_$which" > "$o/two_$which.txt"
  done
  grep '^default' "$o/two_both.txt" | cmp -s - "$o/two_default.txt"
  grep '^paper' "$o/two_both.txt" | cmp -s - "$o/two_paper.txt"
  echo "ctest [$cc] two filters: linked together, each answers as alone ($(wc -l < "$o/two_both.txt") answers)"
  $cc $STRICT -O2 -I"$GEN" tests/c/golden.c "$GEN/slipguard_filter.c" "$GEN/slipguard_f32_filter.c" \
    "$GEN/slipguard_paper_filter.c" "$GEN/slipguard_sched_filter.c" "$GEN/slipguard_plant.c" \
    "$GEN/slipguard_est_filter.c" "$GEN/slipguard_fa_filter.c" "$GEN/slipguard_backup_filter.c" \
    -lm -o "$o/golden"
  for vectors in tests/golden/*.csv; do
    "$o/golden" "$vectors" | sed "s/^/ctest [$cc] /"
  done
  $cc $STRICT -O1 -g $SAN -I"$GEN" tests/c/fuzz.c "$GEN/slipguard_filter.c" "$GEN/slipguard_f32_filter.c" \
    "$GEN/slipguard_sched_filter.c" -lm -o "$o/fuzz"
  ASAN_OPTIONS=detect_leaks=0:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
    "$o/fuzz" "$FUZZ_N" 1 | sed "s/^/ctest [$cc] asan+ubsan /"
  # the backup build (a 30-stage rollout per step) on its own, with a tenth of the inputs
  $cc $STRICT -O1 -g $SAN -I"$GEN" tests/c/fuzz_backup.c "$GEN/slipguard_backup_filter.c" -lm \
    -o "$o/fuzz_backup"
  ASAN_OPTIONS=detect_leaks=0:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
    "$o/fuzz_backup" "$((FUZZ_N / 10))" 1 | sed "s/^/ctest [$cc] asan+ubsan /"
  # the friction estimator (double, float) and the friction-aware filter: FUZZ_N random steps
  $cc $STRICT -O1 -g $SAN -I"$GEN" tests/c/fuzz_est.c "$GEN/slipguard_est_filter.c" \
    "$GEN/slipguard_f32_est_filter.c" "$GEN/slipguard_fa_filter.c" "$GEN/slipguard_sched_filter.c" \
    -lm -o "$o/fuzz_est"
  ASAN_OPTIONS=detect_leaks=0:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
    "$o/fuzz_est" "$FUZZ_N" 1 | sed "s/^/ctest [$cc] asan+ubsan /"
done
echo "ctest: ${#compilers[@]} compiler(s) (${compilers[*]}): all passed"
