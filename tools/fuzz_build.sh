#!/usr/bin/env bash
# Builds the libFuzzer targets into build/fuzz/ (clang 14, ASan + UBSan): the deep ones, a whole
# controller on simulated servos per input (fuzz_line, fuzz_can), and the fast ones, the command
# layer on a controller stub (fuzz_line_fast, fuzz_can_fast: firmware/fuzz/controller_stub.cpp
# linked in place of controller.cpp). Writes the seed corpora from the golden vectors (seeds/
# for fuzz_line, seeds_fast/ its lines, one a file, behind the fast targets' header byte). Shared by
# fuzz_short.sh and bench/fuzz. Prints the path of fuzz_line last.
set -euo pipefail
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
OUT="$ROOT/build/fuzz"
mkdir -p "$OUT"
CXX="${FUZZ_CXX:-clang++-14}"
TARGETS=(fuzz_line fuzz_can fuzz_line_fast fuzz_can_fast)
command -v "$CXX" >/dev/null || { echo "fuzz_build: $CXX missing (apt: clang-14 libfuzzer-14-dev)" >&2; exit 1; }
cd "$ROOT/firmware"
srcs=$(find lib -name '*.cpp' | sort)
stale=0
for t in "${TARGETS[@]}"; do [ -x "$OUT/$t" ] || stale=1; done
# Rebuild only when a source or header is newer than the oldest binary.
oldest=$(ls -tr "${TARGETS[@]/#/$OUT/}" 2>/dev/null | head -1 || true)
if [ "$stale" = 1 ] || [ -n "$(find lib fuzz test/support test/fakes "$ROOT/tools/fuzz_build.sh" -newer "$oldest" -type f | head -1)" ]; then
  objs=()
  pids=()
  mkdir -p "$OUT/obj"
  # Two compilers at a time: the machine's cores are shared. -O2: the fast targets' inputs/s is
  # a goal (issue 10). The harnesses (fuzz/: the checks, the simulated servos, the stub) get no
  # coverage and no ASan instrumentation: only the firmware's edges steer the fuzzer, ASan
  # watches the firmware's every access (the harness' heap is still the checked allocator's), and
  # the checks, half of a fast input's cost, run at compiled speed. The reply writer keeps its
  # edges but not its comparison tracing: its compares are against buffer room, nothing an input
  # steers toward, and they cost the fast line target a fifth of its time.
  for f in $srcs fuzz/*.cpp; do
    o="$OUT/obj/$(echo "$f" | tr '/' '_').o"
    case "$f" in
      fuzz/*) san=(-fsanitize=undefined) ;;
      */proto/proto_write.cpp) objs+=("$o"); san=(-fsanitize=fuzzer-no-link -fno-sanitize-coverage=trace-cmp -fsanitize=address,undefined) ;;
      *) objs+=("$o"); san=(-fsanitize=fuzzer-no-link -fsanitize=address,undefined) ;;
    esac
    "$CXX" -std=c++17 -g -O2 "${san[@]}" -fno-sanitize-recover=undefined \
      -Ilib/miura_ctl/src -Ilib/miura_core/src -Ilib/miura_hal/src -c "$f" -o "$o" &
    pids+=($!)
    if [ ${#pids[@]} -ge 2 ]; then wait "${pids[0]}"; pids=("${pids[@]:1}"); fi
  done
  for p in "${pids[@]}"; do wait "$p"; done
  stubbed=()
  for o in "${objs[@]}"; do
    case "$o" in */lib_miura_ctl_src_controller.cpp.o) ;; *) stubbed+=("$o") ;; esac
  done
  for t in fuzz_line fuzz_can; do
    "$CXX" -fsanitize=fuzzer,address,undefined "${objs[@]}" "$OUT/obj/fuzz_$t.cpp.o" -o "$OUT/$t"
  done
  for t in fuzz_line_fast fuzz_can_fast; do
    "$CXX" -fsanitize=fuzzer,address,undefined "${stubbed[@]}" "$OUT/obj/fuzz_controller_stub.cpp.o" \
      "$OUT/obj/fuzz_$t.cpp.o" -o "$OUT/$t"
  done
fi
rm -rf "$OUT/seeds" "$OUT/seeds_fast"
"$ROOT/.venv/bin/python" "$ROOT/tools/gen_vectors.py" --seeds "$OUT/seeds" >/dev/null
# The fast targets take one request a seed: behind the stub no state carries from line to line.
mkdir -p "$OUT/seeds_fast"
i=0
cat "$OUT/seeds"/* | sort -u | while IFS= read -r line; do
  i=$((i + 1)); printf '\000%s\n' "$line" >"$OUT/seeds_fast/$i"  # gripper, an accept-all stub
done

echo "$OUT/fuzz_line"
