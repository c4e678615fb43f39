#!/usr/bin/env bash
# Builds and runs the controller's doctest suites with g++ directly (no PlatformIO), with the
# native env's flags: for a quick loop while editing. Usage: run_direct.sh [test_dir ...]
set -euo pipefail
HERE="$(cd "$(dirname "$0")" && pwd)"
FW="$(cd "$HERE/../.." && pwd)"
OUT="${TMPDIR:-/tmp}/miura_direct"
mkdir -p "$OUT"
LIB="$FW/lib"
SRCS=$(ls "$LIB"/miura_core/src/*.cpp "$LIB"/miura_ctl/src/*.cpp "$LIB"/miura_ctl/src/{servo,motion,grasp,safety,settings,proto,can}/*.cpp)
FLAGS="-std=c++17 -Wall -Wextra -Werror -fno-exceptions -g -O1 -fsanitize=address,undefined -fno-sanitize-recover=all"
INC="-I$LIB/miura_core/src -I$LIB/miura_hal/src -I$LIB/miura_ctl/src"
dirs=("$@")
[ ${#dirs[@]} -gt 0 ] || dirs=(test_servo test_motion test_settings test_safety test_grasp test_controller)
status=0
for d in "${dirs[@]}"; do
  d="${d%/}"; d="${d##*/}"
  [ -d "$FW/test/$d" ] || continue
  # shellcheck disable=SC2086
  if g++ $FLAGS $INC "$FW/test/$d"/*.cpp $SRCS -o "$OUT/$d"; then
    "$OUT/$d" || status=1
  else
    status=1
  fi
done
exit $status
