/* USART1 on PA9 (TX) / PA10 (RX), AF7, with interrupt-driven ring buffers: the main loop never
 * waits for the line. The transmit buffer holds ≈ 70 samples (0.7 s at 100 Hz).
 * Hardware flow control with the RN-41 (RM0090 §30.3.13): PA11 = CTS (the module's RTS: it
 * holds us off when its radio buffer fills, instead of dropping bytes unseen), PA12 = RTS (the
 * module's CTS: it holds off while our receive register is full). PA11 has a pull-down, so a
 * board without the line wired still sends.
 * The interrupt handler runs from SRAM, so reception goes on during a flash erase; when the
 * receive ring is full it holds the line off (RTS) instead of dropping bytes. */
#include "hal.h"
#include "regs.h"

#define TX_SIZE 4096u
#define RX_SIZE 512u

static volatile uint8_t tx_buf[TX_SIZE], rx_buf[RX_SIZE];
static volatile uint32_t tx_head, tx_tail, rx_head, rx_tail;
static volatile bool rx_held; /* the receive ring was full: the interrupt is held off */
/* QEMU 7.2's USART model raises only the RXNE interrupt, not TXE: there the main loop moves
 * the bytes (usart1_service) and the TX interrupt stays off. */
static bool tx_polled;

static uint32_t baud_rate;

void usart1_set_clock(uint32_t pclk_hz) { USART1->BRR = (pclk_hz + baud_rate / 2) / baud_rate; }

void usart1_init(uint32_t pclk_hz, uint32_t baud) {
    tx_head = tx_tail = rx_head = rx_tail = 0;
    rx_held = false;
    baud_rate = baud;
    RCC->AHB1ENR |= RCC_AHB1ENR_GPIOA;
    RCC->APB2ENR |= RCC_APB2ENR_USART1;
    const uint32_t pins = (1u << 9) | (1u << 10) | (1u << 11) | (1u << 12); /* TX, RX, CTS, RTS */
    GPIOA->AFR[1] = (GPIOA->AFR[1] & ~0xFFFF0u) | (0x7777u << 4);
    GPIOA->PUPDR = gpio_field2(gpio_field2(GPIOA->PUPDR, 1u << 10, GPIO_PULL_UP), 1u << 11, GPIO_PULL_DOWN);
    GPIOA->MODER = gpio_field2(GPIOA->MODER, pins, GPIO_MODE_AF);
    usart1_set_clock(pclk_hz);
    USART1->CR3 = USART_CR3_RTSE | USART_CR3_CTSE;
    USART1->CR1 = USART_CR1_UE | USART_CR1_TE | USART_CR1_RE | USART_CR1_RXNEIE;
    tx_polled = hal_is_qemu();
    nvic_enable(IRQ_USART1, 0x40);
}

void usart1_service(void) {
    while (tx_polled && tx_tail != tx_head && (USART1->SR & USART_SR_TXE)) {
        USART1->DR = tx_buf[tx_tail];
        tx_tail = (tx_tail + 1) % TX_SIZE;
    }
}

RAMFUNC void USART1_IRQHandler(void) {
    uint32_t sr = USART1->SR;
    if (sr & (USART_SR_RXNE | USART_SR_ORE)) {
        uint32_t next = (rx_head + 1) % RX_SIZE;
        if (next == rx_tail) {
            /* Full (the main loop stalled: a flash erase, a burst from the host): leave the byte
             * in DR and hold this interrupt off until usart1_read makes room. RXNE held high
             * deasserts RTS, so the sender waits instead of losing bytes (a lost frame delimiter
             * swallowed the next command). Not by clearing RXNEIE: under QEMU 7.2 that left the
             * interrupt raised and hung the module. */
            rx_held = true;
            nvic_hold(IRQ_USART1);
        } else {
            rx_buf[rx_head] = (uint8_t)USART1->DR; /* also clears an overrun */
            rx_head = next;
        }
    }
    if ((USART1->CR1 & USART_CR1_TXEIE) && (sr & USART_SR_TXE)) {
        if (tx_tail == tx_head) {
            USART1->CR1 &= ~USART_CR1_TXEIE;
        } else {
            USART1->DR = tx_buf[tx_tail];
            tx_tail = (tx_tail + 1) % TX_SIZE;
        }
    }
}

size_t usart1_tx_pending(void) { return (tx_head + TX_SIZE - tx_tail) % TX_SIZE; }

bool usart1_tx_done(void) { return usart1_tx_pending() == 0 && (USART1->SR & USART_SR_TC); }

size_t usart1_write(const uint8_t *data, size_t n) {
    if (n > TX_SIZE - 1 - usart1_tx_pending()) return 0;
    uint32_t h = tx_head;
    for (size_t i = 0; i < n; i++) {
        tx_buf[h] = data[i];
        h = (h + 1) % TX_SIZE;
    }
    tx_head = h;
    if (!tx_polled) USART1->CR1 |= USART_CR1_TXEIE;
    return n;
}

size_t usart1_read(uint8_t *data, size_t max) {
    size_t n = 0;
    while (n < max && rx_tail != rx_head) {
        data[n++] = rx_buf[rx_tail];
        rx_tail = (rx_tail + 1) % RX_SIZE;
    }
    /* Room again: let the held interrupt in (it takes the byte waiting in DR at once). The
     * handler sets rx_held only before this read's room is seen, so no hold is missed. */
    if (n && rx_held) {
        rx_held = false;
        nvic_release(IRQ_USART1);
    }
    return n;
}
