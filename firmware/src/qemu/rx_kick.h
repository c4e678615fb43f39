// Wakes QEMU's main loop after the guest has taken a received byte (MPS2 AN385 TIMER0, a CMSDK
// APB timer at 0x40000000, otherwise unused).
//
// Why: QEMU 7.2's CMSDK UART model holds one received byte, and reading DATA frees it without
// telling the character device (no qemu_chr_fe_accept_input). QEMU then fetches the next byte
// from the socket only on its main loop's next wake-up for any other reason, which made every
// byte of a request cost 25-30 us here. Arming a virtual-clock timer that fires sooner than any
// other wakes the main loop at once (QEMU re-arms its poll on a new earliest deadline). The
// timer is one-shot (RELOAD 0) with its interrupt off, so it costs nothing when no byte flows.
// On a real CMSDK UART reading DATA is all it takes; there the kick is two harmless writes.
#pragma once

namespace qemu {

void rx_kick();

}  // namespace qemu
