#!/usr/bin/env bash
# Builds the libFuzzer targets firmware/fuzz/fuzz_line and fuzz_can into build/fuzz/ (clang 14,
# ASan + UBSan) and writes the line target's seed corpus from the golden vectors. Shared by
# fuzz_short.sh and bench/fuzz. Prints the path of fuzz_line last.
set -euo pipefail
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
OUT="$ROOT/build/fuzz"
mkdir -p "$OUT"
CXX="${FUZZ_CXX:-clang++-14}"
command -v "$CXX" >/dev/null || { echo "fuzz_build: $CXX missing (apt: clang-14 libfuzzer-14-dev)" >&2; exit 1; }
cd "$ROOT/firmware"
srcs=$(find lib -name '*.cpp' | sort)
# Rebuild only when a source or header is newer than the binary.
if [ ! -x "$OUT/fuzz_line" ] || [ ! -x "$OUT/fuzz_can" ] || \
   [ -n "$(find lib fuzz test/support test/fakes -newer "$OUT/fuzz_line" -type f | head -1)" ]; then
  objs=()
  pids=()
  mkdir -p "$OUT/obj"
  # Two compilers at a time: the machine's cores are shared.
  for f in $srcs fuzz/fuzz_line.cpp fuzz/fuzz_can.cpp; do
    o="$OUT/obj/$(echo "$f" | tr '/' '_').o"
    case "$f" in fuzz/*) ;; *) objs+=("$o") ;; esac
    "$CXX" -std=c++17 -g -O1 -fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined \
      -Ilib/miura_ctl/src -Ilib/miura_core/src -Ilib/miura_hal/src -c "$f" -o "$o" &
    pids+=($!)
    if [ ${#pids[@]} -ge 2 ]; then wait "${pids[0]}"; pids=("${pids[@]:1}"); fi
  done
  for p in "${pids[@]}"; do wait "$p"; done
  for t in fuzz_line fuzz_can; do
    "$CXX" -fsanitize=fuzzer,address,undefined "${objs[@]}" "$OUT/obj/fuzz_$t.cpp.o" -o "$OUT/$t"
  done
fi
rm -rf "$OUT/seeds"
"$ROOT/.venv/bin/python" "$ROOT/tools/gen_vectors.py" --seeds "$OUT/seeds" >/dev/null
echo "$OUT/fuzz_line"
