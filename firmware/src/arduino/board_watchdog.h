// The MCU's own watchdog on each Arduino board, and the reset cause it and the reset controller
// leave: AVR WDT (MCUSR), STM32 IWDG (RCC_CSR flags), ESP32 task watchdog (esp_reset_reason).
// Armed in setup(), fed from loop() once per healthy pass. Only the Mega 2560 is compile-checked
// here (tools/avr_compile_check.sh); the STM32 and ESP32 parts need their platforms to build.
#pragma once

#include <Arduino.h>

#include "hal.h"

#if defined(__AVR__)
#include <avr/wdt.h>
#elif defined(ARDUINO_ARCH_STM32)
#include <IWatchdog.h>
#elif defined(ARDUINO_ARCH_ESP32)
#include <esp_system.h>
#include <esp_task_wdt.h>
#endif

namespace board {

constexpr uint32_t kWatchdogMs = 500;

// Reads and clears the reset cause. Call first thing in setup().
inline miura::ResetCause reset_cause() {
#if defined(__AVR__)
    const uint8_t r = MCUSR;
    MCUSR = 0;
    wdt_disable();  // a watchdog reset leaves the WDT running at its shortest period
    if (r & _BV(WDRF)) return miura::ResetCause::watchdog;
    if (r & _BV(BORF)) return miura::ResetCause::brownout;
    if (r & _BV(EXTRF)) return miura::ResetCause::pin;
    if (r & _BV(PORF)) return miura::ResetCause::power;
    return miura::ResetCause::unknown;
#elif defined(ARDUINO_ARCH_STM32)
    miura::ResetCause c = miura::ResetCause::unknown;
    if (__HAL_RCC_GET_FLAG(RCC_FLAG_IWDGRST) || __HAL_RCC_GET_FLAG(RCC_FLAG_WWDGRST)) c = miura::ResetCause::watchdog;
    else if (__HAL_RCC_GET_FLAG(RCC_FLAG_SFTRST)) c = miura::ResetCause::software;
    else if (__HAL_RCC_GET_FLAG(RCC_FLAG_BORRST)) c = miura::ResetCause::brownout;
    else if (__HAL_RCC_GET_FLAG(RCC_FLAG_PORRST)) c = miura::ResetCause::power;
    else if (__HAL_RCC_GET_FLAG(RCC_FLAG_PINRST)) c = miura::ResetCause::pin;
    __HAL_RCC_CLEAR_RESET_FLAGS();
    return c;
#elif defined(ARDUINO_ARCH_ESP32)
    switch (esp_reset_reason()) {
    case ESP_RST_POWERON: return miura::ResetCause::power;
    case ESP_RST_TASK_WDT:
    case ESP_RST_INT_WDT:
    case ESP_RST_WDT: return miura::ResetCause::watchdog;
    case ESP_RST_SW:
    case ESP_RST_PANIC: return miura::ResetCause::software;
    case ESP_RST_EXT: return miura::ResetCause::pin;
    case ESP_RST_BROWNOUT: return miura::ResetCause::brownout;
    default: return miura::ResetCause::unknown;
    }
#else
    return miura::ResetCause::unknown;
#endif
}

class Watchdog final : public miura::HwWatchdog {
public:
    void start() {
#if defined(__AVR__)
        wdt_enable(WDTO_500MS);
#elif defined(ARDUINO_ARCH_STM32)
        IWatchdog.begin(kWatchdogMs * 1000UL);
#elif defined(ARDUINO_ARCH_ESP32)
        esp_task_wdt_init(1, true);  // seconds, panic (= reset) on expiry
        esp_task_wdt_add(nullptr);   // the loop task
#endif
    }
    void feed() override {
#if defined(__AVR__)
        wdt_reset();
#elif defined(ARDUINO_ARCH_STM32)
        IWatchdog.reload();
#elif defined(ARDUINO_ARCH_ESP32)
        esp_task_wdt_reset();
#endif
    }
};

}  // namespace board
