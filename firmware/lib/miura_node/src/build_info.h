#pragma once
// The image's identity, as the build gives it (firmware/build_id_script.py for PlatformIO,
// tools/avr_build.sh for the offline Mega build; the formula is tools/build_id.py). A build
// that names neither (an ad-hoc compile) says so instead of claiming an id.
#ifndef MIURA_BUILD_ID
#define MIURA_BUILD_ID "none"
#endif
#ifndef MIURA_FW_VERSION
#define MIURA_FW_VERSION "unversioned"
#endif
