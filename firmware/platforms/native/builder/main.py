# SCons builder of the offline host platform: the host's gcc/g++ build either a program (unit
# tests, the SIL executable) or, with `custom_artifact = shared`, a shared library that the host
# loads in-process with ctypes (the SIL in-process transport).
import os
import sys

from SCons.Script import AlwaysBuild, Default, DefaultEnvironment

env = DefaultEnvironment()
for tool in ("gcc", "g++", "gnulink", "ar"):
    env.Tool(tool)
env.Replace(CC="gcc", CXX="g++", AR="ar", RANLIB="ranlib", PROGSUFFIX="")
if env.get("LINKCOMSTR"):  # quiet mode: say "Linking" for the shared library too
    env.Replace(SHLINKCOMSTR=env["LINKCOMSTR"])

# custom_artifact: program (default), shared, or none for a test-only environment, which
# `pio run` then passes over instead of failing with "Nothing to build".
artifact = (env.GetProjectOption("custom_artifact", "program") or "program").strip()
if "test" in env.GetBuildType():
    artifact = "program"  # a test run always needs its doctest executable
if artifact not in ("program", "shared", "none"):
    sys.stderr.write(
        "Error: custom_artifact must be 'program', 'shared' or 'none', not '%s'\n" % artifact
    )
    env.Exit(1)
if artifact == "none":
    print("%s builds only with `pio test -e %s`" % (env["PIOENV"], env["PIOENV"]))
    Default(None)
    env.Exit(0)


def build_shared_library(env):
    # Every object of the library (project libraries included) must be position-independent,
    # so the flag goes in before the library builders clone this environment.
    env.Append(CCFLAGS=["-fPIC"], LINKFLAGS=["-Wl,--no-undefined"])
    # The objects are compiled once with -fPIC, so static and shared objects are the same.
    env["STATIC_AND_SHARED_OBJECTS_ARE_THE_SAME"] = 1
    env.ProcessProgramDeps()
    env.ProcessProjectDeps()
    if env.get("LIBS"):
        env.Prepend(_LIBFLAGS="-Wl,--start-group ")
        env.Append(_LIBFLAGS=" -Wl,--end-group")
    name = env.GetProjectOption("custom_shared_name", "") or env.subst("$PROGNAME")
    lib = env.SharedLibrary(
        os.path.join("$BUILD_DIR", "lib%s.so" % name.strip()), env["PIOBUILDFILES"]
    )
    env.Replace(PIOMAINPROG=lib)
    print("Building shared library lib%s.so" % name.strip())
    return lib


if artifact == "shared":
    target = build_shared_library(env)
else:
    target = env.BuildProgram()
    # `pio run -t exec` (and `-t upload`) run the program on this host.
    AlwaysBuild(
        env.Alias("exec", target, env.VerboseAction("$SOURCE $PROGRAM_ARGS", "Executing $SOURCE"))
    )
    AlwaysBuild(env.Alias("upload", target, env.VerboseAction("$SOURCE", "Executing $SOURCE")))

Default([target])
