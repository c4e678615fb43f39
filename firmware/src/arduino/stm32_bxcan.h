// CAN on STM32F4 boards (bxCAN1 through the STM32 Arduino core's HAL; needs an external
// transceiver). Built when the environment defines MIURA_STM32_CAN and HAL_CAN_MODULE_ENABLED
// (platformio.ini's nucleo_f446re does); its frames go to the same dispatcher as the serial link.
//
// Not compile-checked on the project's CI machines: the ststm32 platform cannot be downloaded
// there. It uses only the HAL_CAN_* calls of the STM32F4 HAL.
#pragma once

#if defined(MIURA_STM32_CAN)

#include <Arduino.h>
#include <string.h>

#include "hal.h"

namespace miura {

class Stm32BxCanPort final : public CanPort {
public:
    // CAN1 on PB8 (RX) / PB9 (TX), alternate function 9; 500 kbit/s with 18 time quanta per bit
    // (sample point 78 %), the prescaler taken from the actual APB1 clock.
    bool begin() {
        __HAL_RCC_CAN1_CLK_ENABLE();
        __HAL_RCC_GPIOB_CLK_ENABLE();
        GPIO_InitTypeDef io;
        memset(&io, 0, sizeof io);
        io.Pin = GPIO_PIN_8 | GPIO_PIN_9;
        io.Mode = GPIO_MODE_AF_PP;
        io.Pull = GPIO_NOPULL;
        io.Speed = GPIO_SPEED_FREQ_VERY_HIGH;
        io.Alternate = GPIO_AF9_CAN1;
        HAL_GPIO_Init(GPIOB, &io);

        const uint32_t tq_per_bit = 18;
        const uint32_t prescaler = HAL_RCC_GetPCLK1Freq() / (500000u * tq_per_bit);
        if (prescaler < 1 || prescaler > 1024) return false;
        memset(&h_, 0, sizeof h_);
        h_.Instance = CAN1;
        h_.Init.Prescaler = prescaler;
        h_.Init.Mode = CAN_MODE_NORMAL;
        h_.Init.SyncJumpWidth = CAN_SJW_1TQ;
        h_.Init.TimeSeg1 = CAN_BS1_13TQ;
        h_.Init.TimeSeg2 = CAN_BS2_4TQ;
        h_.Init.AutoBusOff = ENABLE;      // recover from bus-off without a reset
        h_.Init.AutoRetransmission = ENABLE;
        if (HAL_CAN_Init(&h_) != HAL_OK) return false;

        CAN_FilterTypeDef f;  // every id into FIFO 0: the CAN link filters by node itself
        memset(&f, 0, sizeof f);
        f.FilterBank = 0;
        f.FilterMode = CAN_FILTERMODE_IDMASK;
        f.FilterScale = CAN_FILTERSCALE_32BIT;
        f.FilterFIFOAssignment = CAN_RX_FIFO0;
        f.FilterActivation = ENABLE;
        f.SlaveStartFilterBank = 14;
        ok_ = HAL_CAN_ConfigFilter(&h_, &f) == HAL_OK && HAL_CAN_Start(&h_) == HAL_OK;
        return ok_;
    }

    // Never waits: a full set of mailboxes or an empty FIFO answers false at once.
    bool send(const CanFrame& fr) override {
        if (!ok_ || fr.len > 8 || HAL_CAN_GetTxMailboxesFreeLevel(&h_) == 0) return false;
        CAN_TxHeaderTypeDef t;
        memset(&t, 0, sizeof t);
        const bool ext = (fr.id & CAN_ID_EXTENDED) != 0;
        t.IDE = ext ? CAN_ID_EXT : CAN_ID_STD;
        if (ext) t.ExtId = fr.id & ~CAN_ID_EXTENDED; else t.StdId = fr.id;
        t.RTR = CAN_RTR_DATA;
        t.DLC = fr.len;
        uint8_t data[8];
        memcpy(data, fr.data, fr.len);
        uint32_t mailbox = 0;
        return HAL_CAN_AddTxMessage(&h_, &t, data, &mailbox) == HAL_OK;
    }

    bool recv(CanFrame* fr) override {
        if (!ok_ || HAL_CAN_GetRxFifoFillLevel(&h_, CAN_RX_FIFO0) == 0) return false;
        CAN_RxHeaderTypeDef r;
        uint8_t data[8];
        if (HAL_CAN_GetRxMessage(&h_, CAN_RX_FIFO0, &r, data) != HAL_OK) return false;
        if (r.RTR != CAN_RTR_DATA || r.DLC > 8) return false;  // no remote frames in the mapping
        fr->id = r.IDE == CAN_ID_EXT ? (r.ExtId | CAN_ID_EXTENDED) : r.StdId;
        fr->len = static_cast<uint8_t>(r.DLC);
        memcpy(fr->data, data, fr->len);
        return true;
    }

private:
    CAN_HandleTypeDef h_;
    bool ok_ = false;
};

}  // namespace miura

#endif  // MIURA_STM32_CAN
