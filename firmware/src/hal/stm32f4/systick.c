/* SysTick time base: a 1 ms interrupt and µs resolution from the counter (PM0214 §4.5). The
 * handler runs from SRAM (with the vector table there, board.c) so that the clock keeps
 * counting while a flash erase stalls everything fetched from flash (RM0090 §3.5).
 *
 * The QEMU image (FW_SIMULATED) counts its µs on TIM2 instead. QEMU's SysTick loses ticks while
 * the host is busy (a late tick fires once, not once per period missed), so on a loaded machine
 * a module's clock ran at 40–60 % of real time, which no clock fit can follow. QEMU computes
 * TIM2's counter from its virtual clock at every read, and without -icount that clock is the
 * host's: the module keeps real time however little CPU it gets (with -icount it keeps
 * instruction time, like the rest of the machine). SysTick still wakes the main loop. */
#include "hal.h"
#include "regs.h"

volatile uint64_t systick_ms_count;
static uint32_t ticks_per_us;

#if FW_SIMULATED
#define TIM2_CR1 (*(REG *)0x40000000u)
#define TIM2_EGR (*(REG *)0x40000014u)
#define TIM2_CNT (*(REG *)0x40000024u)
#define TIM2_PSC (*(REG *)0x40000028u)
#define TIM2_ARR (*(REG *)0x4000002Cu)
/* QEMU's STM32 timers count at 1 GHz before the prescaler. */
#define QEMU_TIMER_HZ 1000000000u

/* 32 bits at 1 MHz, widened here (the main loop reads it far more often than every 71 min). */
static uint32_t tim2_origin, tim2_last_us;
static uint64_t tim2_wraps_us;

static void tim2_start(void) {
    TIM2_PSC = QEMU_TIMER_HZ / 1000000u - 1u;
    TIM2_ARR = 0xFFFFFFFFu;
    TIM2_EGR = 1u;          /* UG: load the prescaler */
    TIM2_CR1 = 1u;          /* CEN */
    tim2_origin = TIM2_CNT; /* time from the start, as on the chip */
    tim2_last_us = 0;
    tim2_wraps_us = 0;
}
#endif

RAMFUNC void SysTick_Handler(void) { systick_ms_count++; }

void systick_set_clock(uint32_t core_hz) {
    ticks_per_us = core_hz / 1000000u;
    SYSTICK->LOAD = core_hz / 1000u - 1u;
}

void systick_init(uint32_t core_hz) {
    systick_ms_count = 0;
    systick_set_clock(core_hz);
    SYSTICK->VAL = 0;
    SYSTICK->CTRL = 7u; /* core clock, interrupt, enable */
#if FW_SIMULATED
    tim2_start();
#endif
}

#if FW_SIMULATED
uint64_t time_us(void) {
    uint32_t primask;
    __asm volatile("mrs %0, primask\n cpsid i" : "=r"(primask)::"memory");
    const uint32_t elapsed_us = TIM2_CNT - tim2_origin;
    if (elapsed_us < tim2_last_us) tim2_wraps_us += 1ull << 32;
    tim2_last_us = elapsed_us;
    const uint64_t us = tim2_wraps_us + elapsed_us;
    __asm volatile("msr primask, %0" ::"r"(primask) : "memory");
    return us;
}
#else
uint64_t time_us(void) {
    /* Read the ms count around the counter: if a tick came in between, read again. */
    for (;;) {
        HW_POLL();
        uint64_t ms = systick_ms_count;
        uint32_t val = SYSTICK->VAL;
        uint32_t pending = SCB_ICSR & SCB_ICSR_PENDSTSET;
        if (ms == systick_ms_count && !pending) {
            uint32_t elapsed = SYSTICK->LOAD - val;
            return ms * 1000u + elapsed / ticks_per_us;
        }
    }
}
#endif
