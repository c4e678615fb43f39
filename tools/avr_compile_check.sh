#!/usr/bin/env bash
# The offline Mega 2560 build of the Arduino composition root (firmware/src/arduino/) against
# Debian's Arduino AVR core (arduino-core-avr, gcc-avr, avr-libc; see tools/apt-packages.txt),
# and its check. No PlatformIO registry needed. Writes, in out_dir:
#   miura_mega2560.elf, miura_mega2560.hex (what avrdude uploads), build_id.json (the image's
#   build id, tools/build_id.py, for environment megaatmega2560; hello reports the same id)
# Prints the image's flash and RAM use and fails when it does not build or does not fit.
# The version is $MIURA_FW_VERSION, else firmware/VERSION.
# Usage: tools/avr_compile_check.sh [out_dir]   (exit 0 = ok)
#        AVR_PRINT_BUILD_ID=1 tools/avr_compile_check.sh   prints the id the build would have
set -euo pipefail
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
OUT="${1:-${TMPDIR:-/tmp}/miura_avr_check}"
CORE=/usr/share/arduino/hardware/arduino/avr
FW="$ROOT/firmware"
CORE_SRC="${MIURA_CORE_SRC:-$FW/lib/miura_core/src}"
JOBS="${AVR_JOBS:-2}"

for tool in avr-gcc avr-g++ avr-ar avr-size avr-nm avr-objcopy; do
  command -v "$tool" >/dev/null || { echo "avr_compile_check: $tool missing (apt: gcc-avr avr-libc)" >&2; exit 1; }
done
[ -d "$CORE/cores/arduino" ] || { echo "avr_compile_check: $CORE missing (apt: arduino-core-avr)" >&2; exit 1; }


MCU="-mmcu=atmega2560"
# DECIMAL_DIG: Debian's core does not build without it (platform-notes.md). The limit macros:
# avr-libc's <stdint.h> defines INT32_MAX and friends in C++ only when asked.
# The image drives both UARTs itself, each ring sized for its port (firmware/src/arduino/
# avr_cmd_uart.h, avr_bus_uart.h): the core's HardwareSerial has one ring size for every port.
DEFS="-DF_CPU=16000000L -DARDUINO=10807 -DARDUINO_AVR_MEGA2560 -DARDUINO_ARCH_AVR -DDECIMAL_DIG=9 \
      -D__STDC_LIMIT_MACROS -D__STDC_CONSTANT_MACROS"
INC="-I$CORE/cores/arduino -I$CORE/variants/mega -I$CORE/libraries/EEPROM/src -I$OUT/inc \
     -I$CORE_SRC -I$FW/lib/miura_hal/src -I$FW/lib/miura_ctl/src -I$FW/lib/miura_node/src -I$FW/src/arduino"
# The code generation flags: tools/avr_build_flags.txt (with why each is there).
AVR_BUILD_FLAGS="$(grep -v '^#' "$ROOT/tools/avr_build_flags.txt" | tr '\n' ' ')"
COMMON="$MCU $DEFS $AVR_BUILD_FLAGS -Wall"
CXXFLAGS="$COMMON -std=gnu++1z -fno-exceptions -fno-threadsafe-statics -fno-rtti"
# -fstack-usage: per-function frames (*.su beside the objects), to check the stack budget below.
OURFLAGS="$CXXFLAGS -Wextra -Werror -fstack-usage"
CFLAGS="$COMMON -std=gnu11"
LINKFLAGS="$MCU $AVR_BUILD_FLAGS -Wl,--gc-sections"
# The build id covers every flag above (and the sources, version and environment), so it is
# computed before the id itself joins our objects' flags.
ENV_NAME=megaatmega2560
VERSION="$(python3 -c 'import sys; sys.path.insert(0, sys.argv[1]); import build_id; print(build_id.default_version())' "$ROOT/tools")"
BUILD_ID="$(python3 "$ROOT/tools/build_id.py" --env "$ENV_NAME" --version "$VERSION" \
            --flags="$CFLAGS | $CXXFLAGS | $OURFLAGS | $LINKFLAGS")"
OURFLAGS="$OURFLAGS -DMIURA_BUILD_ID=\"$BUILD_ID\" -DMIURA_FW_VERSION=\"$VERSION\""
# AVR_PRINT_BUILD_ID=1: only say which id a build would have now (the host's staleness check).
if [ "${AVR_PRINT_BUILD_ID:-}" = 1 ]; then echo "$BUILD_ID"; exit 0; fi

rm -rf "$OUT"; mkdir -p "$OUT/obj" "$OUT/inc"
# jsmn (libjsmn-dev) is the one system header the command layer uses; give avr-g++ just it,
# not the host's /usr/include.
[ -f /usr/include/jsmn.h ] && ln -s /usr/include/jsmn.h "$OUT/inc/jsmn.h"

list="$OUT/list"; : > "$list"
for f in "$CORE"/cores/arduino/*.c; do echo "c $f core" >> "$list"; done
for f in "$CORE"/cores/arduino/*.cpp; do echo "cpp $f core" >> "$list"; done
for f in "$CORE"/cores/arduino/*.S; do echo "S $f core" >> "$list"; done
# Every library is compiled (the linker drops what the Arduino root does not use), so lib code
# that breaks on a 16-bit-int target fails here even before a root uses it.
for f in $(find "$CORE_SRC" "$FW/lib/miura_ctl/src" "$FW/lib/miura_node/src" "$FW/src/arduino" -name '*.cpp' | sort); do
  echo "cpp $f ours" >> "$list"
done

run_one() {
  local kind=$1 src=$2 who=$3
  local base; base="$(echo "${src#/}" | sed 's|/|_|g')"
  local obj="$OUT/obj/$base.o" log="$OUT/log/$base.log"
  case "$kind" in
    c)   avr-gcc $CFLAGS $INC -c "$src" -o "$obj" ;;
    S)   avr-gcc $MCU $DEFS -x assembler-with-cpp $INC -c "$src" -o "$obj" ;;
    cpp) if [ "$who" = ours ]; then avr-g++ $OURFLAGS $INC -c "$src" -o "$obj";
         else avr-g++ $CXXFLAGS -w $INC -c "$src" -o "$obj"; fi ;;
  esac > "$log" 2>&1 || { echo "$src" >> "$OUT/failed"; return 0; }
}
export -f run_one
export OUT CFLAGS CXXFLAGS OURFLAGS INC MCU DEFS
mkdir -p "$OUT/log"; : > "$OUT/failed"
xargs -P "$JOBS" -L 1 bash -c 'run_one "$0" "$1" "$2"' < "$list"
if [ -s "$OUT/failed" ]; then
  echo "avr_compile_check: $(wc -l < "$OUT/failed") files do not compile for the ATmega2560 (avr-g++ $(avr-g++ -dumpversion)); distinct errors:" >&2
  cat "$OUT"/log/*.log | grep -E "error" | sed "s|$ROOT/||" | sort | uniq -c | sort -rn | head -20 >&2
  echo "  (per-file logs in $OUT/log)" >&2
  exit 1
fi
# The core goes in as an archive, as the Arduino builders link it: only the members the program
# refers to are linked, so a UART it never names (Serial2, Serial3: 157 bytes of RAM each)
# stays out.
rm -f "$OUT/core.a"
avr-ar rcs "$OUT/core.a" "$OUT"/obj/usr_share_arduino_*.o
ours=$(ls "$OUT"/obj/*.o | grep -v '/obj/usr_share_arduino_')
fits=1
# shellcheck disable=SC2086
if ! avr-g++ $LINKFLAGS -o "$OUT/miura_mega2560.elf" $ours "$OUT/core.a" -lm 2> "$OUT/link.log"; then
  grep -q "not within region" "$OUT/link.log" || { cat "$OUT/link.log" >&2; echo "avr_compile_check: link FAILED" >&2; exit 1; }
  # Out of RAM: link again with room to spare, only to measure by how much.
  fits=0
  # shellcheck disable=SC2086
  avr-g++ $LINKFLAGS -Wl,--defsym=__DATA_REGION_LENGTH__=0xff00 \
    -o "$OUT/miura_mega2560.elf" $ours "$OUT/core.a" -lm || { echo "avr_compile_check: link FAILED" >&2; exit 1; }
fi
avr-size -A "$OUT/miura_mega2560.elf" > "$OUT/size.txt"
text=$(awk '$1==".text"{print $2}' "$OUT/size.txt")
data=$(awk '$1==".data"{print $2}' "$OUT/size.txt")
bss=$(awk '$1==".bss"{print $2}' "$OUT/size.txt")
ram=$((data + bss))
# What static RAM must leave free: the deepest call chain is a request line being parsed, loop ->
# proto_stream_feed -> proto_handle_line -> proto_json_parse (about 2.45 KB with avr-g++ 5.4 -Os;
# a config_set through design_init is about as deep), plus the interrupts' frames. The largest
# frames are printed below, so a change that deepens the chain shows up here.
STACK="${AVR_STACK_BUDGET:-2560}"
limit=$((8192 - STACK))
echo "avr_compile_check: atmega2560 flash $((text + data)) of 253952 bytes, static RAM $ram of 8192 bytes" \
     "(data $data + bss $bss; at most $limit, leaving $STACK for the stack)"
echo "avr_compile_check: largest stack frames (bytes):"
cat "$OUT"/obj/*.su 2>/dev/null | sort -t"$(printf '\t')" -k2 -n | tail -4 |
  awk -F'\t' '{n=$1; sub(/\(.*/, "", n); sub(/.*[ :]/, "", n); printf "    %5d %s\n", $2, n}'
if [ "$fits" = 0 ] || [ $((text + data)) -gt 253952 ] || [ "$ram" -gt "$limit" ]; then
  echo "avr_compile_check: image does not fit (static RAM must leave $STACK bytes for the stack); largest RAM users:" >&2
  avr-nm -S --size-sort -C "$OUT/miura_mega2560.elf" | awk '$3 ~ /^[bBdD]$/' | tail -8 | sed 's/^/    /' >&2
  exit 1
fi
avr-objcopy -O ihex -R .eeprom "$OUT/miura_mega2560.elf" "$OUT/miura_mega2560.hex"
# The artifact only once the image exists: the host trusts build_id.json to name the .hex beside it.
python3 -c 'import sys, pathlib; sys.path.insert(0, sys.argv[1]); import build_id
build_id.write_artifact(pathlib.Path(sys.argv[2]), *sys.argv[3:])' "$ROOT/tools" "$OUT" "$BUILD_ID" "$VERSION" "$ENV_NAME"
echo "avr_compile_check: build $BUILD_ID (version $VERSION)"
echo "avr_compile_check: ok ($OUT/miura_mega2560.hex)"
