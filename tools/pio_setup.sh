#!/usr/bin/env bash
# Prepare the project-local PlatformIO core so that `pio run` and `pio test` never touch the
# network (docs/platform-notes.md, "PlatformIO"). Idempotent: safe to run before every build.
#
# What it does, and why:
# - The core lives in <repo>/.pio-core (git-ignored): a failed symlink:// install leaves a
#   stale *.pio-link behind that breaks every later run, and a per-clone core keeps that local.
# - tool-scons would be downloaded from PlatformIO's registry; a link file makes PlatformIO use
#   the small shim package in firmware/toolchains/tool-scons, which runs SCons from PyPI.
# - The upgrade check and telemetry would try the network after every command.
set -euo pipefail
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
CORE="$ROOT/.pio-core"
PY="${PY:-$ROOT/.venv/bin/python}"
SCONS_PKG="$ROOT/firmware/toolchains/tool-scons"

if [ -n "${PLATFORMIO_CORE_DIR:-}" ] && [ "$PLATFORMIO_CORE_DIR" != "$CORE" ]; then
  echo "pio_setup: warning: PLATFORMIO_CORE_DIR=$PLATFORMIO_CORE_DIR, but this project uses $CORE" >&2
fi
[ -x "$PY" ] || { echo "pio_setup: $PY missing; run tools/setup.sh first" >&2; exit 1; }

mkdir -p "$CORE/packages" "$CORE/platforms"

"$PY" - "$CORE" "$ROOT" "$SCONS_PKG" <<'EOF'
import json
import os
import sys
import time

core, root, scons_pkg = sys.argv[1:4]

# A link is stale when its folder is gone, has no manifest, or belongs to another clone of the
# project (an old checkout path): PlatformIO re-creates the ones it needs from platformio.ini.
for sub, manifest in (("packages", "package.json"), ("platforms", "platform.json")):
    folder = os.path.join(core, sub)
    for name in sorted(os.listdir(folder)):
        path = os.path.join(folder, name)
        if not name.endswith(".pio-link"):
            continue
        try:
            with open(path, encoding="utf-8") as fp:
                data = json.load(fp)
            target = data["spec"]["uri"][len("symlink://"):]
            if not os.path.isabs(target):
                target = os.path.join(data["cwd"], target)
            target = os.path.realpath(target)
            ok = os.path.isfile(os.path.join(target, manifest)) and (
                target + os.sep).startswith(os.path.realpath(root) + os.sep)
        except (OSError, ValueError, KeyError, TypeError):
            ok = False
        if not ok:
            os.remove(path)
            print(f"pio_setup: removed stale {sub}/{name}")

# owner "platformio" because PlatformIO looks its core packages up as platformio/tool-scons.
link = {
    "cwd": root,
    "spec": {
        "owner": "platformio",
        "id": None,
        "name": "tool-scons",
        "requirements": None,
        "uri": "symlink://" + scons_pkg,
    },
}
link_path = os.path.join(core, "packages", "tool-scons.pio-link")
with open(link_path, "w", encoding="utf-8") as fp:
    json.dump(link, fp)

state_path = os.path.join(core, "appstate.json")
try:
    with open(state_path, encoding="utf-8") as fp:
        state = json.load(fp)
except (OSError, ValueError):
    state = {}
settings = state.setdefault("settings", {})
settings["enable_telemetry"] = False
settings["check_platformio_interval"] = 36500
# check_platformio_upgrade() returns early on its first call only when a last check is recorded.
state.setdefault("last_check", {})["platformio_upgrade"] = int(time.time())
with open(state_path, "w", encoding="utf-8") as fp:
    json.dump(state, fp, indent=2)
EOF

scons_version="$("$PY" -c 'import SCons; print(SCons.__version__)' 2>/dev/null || true)"
case "$scons_version" in
  4.11.1) ;;
  *) echo "pio_setup: SCons 4.11.1 expected in $PY, found '${scons_version:-none}'" >&2; exit 1 ;;
esac
echo "pio_setup: offline PlatformIO core ready in $CORE"
