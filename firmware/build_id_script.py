# PlatformIO pre-script of every environment: computes the build id (tools/build_id.py, the one
# formula), gives it and the version to the compiler (MIURA_BUILD_ID, MIURA_FW_VERSION) and
# writes $BUILD_DIR/build_id.json next to the image. A pre-script, so the defines reach every
# library builder, which clone this environment later.
import importlib.util
import os

Import("env")  # noqa: F821 (SCons)

_root = os.path.dirname(env.subst("$PROJECT_DIR"))  # noqa: F821
_spec = importlib.util.spec_from_file_location("miura_build_id", os.path.join(_root, "tools", "build_id.py"))
_bid = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(_bid)


def _opt(name):
    v = env.GetProjectOption(name, "")  # noqa: F821
    return " ".join(v) if isinstance(v, (list, tuple)) else str(v or "")


_version = _bid.default_version()
_env_name = env["PIOENV"]  # noqa: F821
# The flags as platformio.ini gives them (not the expanded command lines, which hold paths).
_flags = " ".join(_opt(n) for n in ("platform", "board", "framework", "build_flags", "build_unflags",
                                    "build_src_filter", "custom_ldscript", "custom_speed_sources"))
_id = _bid.build_id(_flags, _version, _env_name)
env.Append(CPPDEFINES=[("MIURA_BUILD_ID", env.StringifyMacro(_id)),  # noqa: F821
                       ("MIURA_FW_VERSION", env.StringifyMacro(_version))])  # noqa: F821
_bid.write_artifact(__import__("pathlib").Path(env.subst("$BUILD_DIR")), _id, _version, _env_name)  # noqa: F821
