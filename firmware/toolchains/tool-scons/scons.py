# PlatformIO runs "<python> <tool-scons>/scons.py ..." with the venv's python, which already has
# SCons from PyPI: this shim only forwards to it, so no SCons copy lives in the repository.
import sys

import SCons.Script

if __name__ == "__main__":
    sys.exit(SCons.Script.main())
