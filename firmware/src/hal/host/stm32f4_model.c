/* The STM32F405 register-file model (stm32f4_model.h). One poll: look at what the firmware
 * wrote since the last one, stall if it runs from a busy flash, move time on, dispatch a pending
 * interrupt. */
#include "stm32f4_model.h"

#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <string.h>

#include "hal/stm32f4/hal.h"

stm32_regfile_t stm32_regfile;
stm32_model_stats_t stm32_model_stats;

typedef void (*vector_t)(void);
extern const vector_t vector_table[16 + N_IRQ];
void Default_Handler(void);
/* The SRAM code section (RAMFUNC) as the host linker lays it out. */
extern const char __start_ramfunc[] __attribute__((weak));
extern const char __stop_ramfunc[] __attribute__((weak));

#define HSI_HZ 16000000u
#define HSE_STARTUP_NS 2000000u
#define PLL_LOCK_NS 200000u
#define LSI_STARTUP_NS 40000u
#define FLASH_PROGRAM_NS 16000u
#define OPTION_PROGRAM_NS 20000000u
#define WATCH_BYTES 4096u /* the part of each flash slot the model compares for CPU writes */
#define SPI_IDLE 0xDEAD0000u
#define USART_EMPTY 0x200u
#define USART_RX(b) (0x100u | (b))
#define RN41_BAUD 115200u
#define EXC_NMI 2u
#define EXC_SYSTICK 15u
#define EXC_USART1 (16u + IRQ_USART1)
#define QUANTUM_NS 50u /* one poll: a few instructions of a wait loop */
#define IDLE_QUANTUM_NS 1000u
#define WFI_QUANTUM_NS 10000u /* asleep: interrupts are taken at most 10 µs late */

typedef enum { SPI_WAIT_WRITE, SPI_SHIFTING, SPI_WAIT_READ } spi_state_t;

typedef struct {
    spi_t *regs;
    spi_state_t state;
    uint64_t ready_poll; /* the poll that set RXNE */
    uint8_t tx;
    uint64_t done_ns;
    stm32_spi_peer_t peer;
    spi_t shadow;
} spi_model_t;

static struct {
    stm32_model_config_t cfg;
    uint64_t t_ns, run_end_ns;
    jmp_buf *jb;
    const char *fault;
    char fault_text[200];
    uint32_t csr_flags; /* reset flags of the last reset */
    uint32_t optcr;     /* the option bytes (non-volatile) */
    uint32_t optcr_pending;
    int bor_active; /* the BOR level loaded at the last reset */
    uint32_t vdd_mv, vdda_mv;
    uint32_t analog_mv[19];
    int input[3][16];
    uint32_t quiet;
    uint64_t polls;
    bool primask, in_isr;
    /* RCC */
    uint64_t hse_ready_ns, pll_ready_ns, lsi_ready_ns;
    bool hse_failed, clock_stopped;
    uint32_t hclk, pclk1, pclk2;
    uint32_t clock_key[7];
    rcc_t rcc_shadow;
    /* SysTick */
    uint64_t st_acc;
    uint32_t st_val;
    bool pend_systick, pend_nmi;
    /* GPIO */
    gpio_t gpio_shadow[3];
    uint16_t cs_level; /* effective level of the port B chip selects */
    /* USART1 */
    usart_t usart_shadow;
    int tdr;   /* −1 empty */
    int shift; /* −1 idle */
    uint64_t shift_end_ns, rx_next_ns;
    uint8_t rx_byte;
    stm32_uart_peer_t uart;
    /* SPI */
    spi_model_t spi[2];
    /* FLASH */
    uint8_t flash[2][128 * 1024]; /* true contents */
    bool cr_locked, opt_locked, keys_dead, pg_was_set;
    int key_step, optkey_step;
    uint32_t flash_sr;
    uint64_t flash_busy_until;
    int flash_op; /* 0 none, 1 erase, 2 program, 3 option bytes */
    int erase_sector;
    struct {
        uintptr_t line; /* 16-byte line address, 0 empty */
        uint8_t data[16];
        uint32_t used;
    } dcache[8];
    uint32_t dcache_clock;
    /* PWR, ADC */
    pwr_t pwr_shadow;
    adc_t adc_shadow;
    adc_common_t adcc_shadow;
    uint64_t adon_ns, tsvrefe_ns, conv_end_ns;
    bool converting;
    unsigned conv_channel;
    uint64_t conv_start_ns;
    /* IWDG */
    bool iwdg_running, iwdg_unlocked;
    uint32_t iwdg_counter, iwdg_pr, iwdg_rlr;
    uint64_t iwdg_acc, iwdg_update_until;
} M;

/* ---- ending a run ---- */

static __attribute__((noreturn)) void end_run(stm32_event_t why) {
    /* A reset adds its flags to those not yet cleared with RMVF (§7.3.21). */
    const uint32_t kept = stm32_regfile.rcc.CSR & 0xFE000000u;
    switch (why) {
    case STM32_RESET_SOFTWARE: M.csr_flags = kept | RCC_CSR_SFTRSTF | RCC_CSR_PINRSTF; break;
    case STM32_RESET_WATCHDOG: M.csr_flags = kept | RCC_CSR_IWDGRSTF | RCC_CSR_PINRSTF; break;
    case STM32_RESET_BROWNOUT: M.csr_flags = kept | RCC_CSR_BORRSTF | RCC_CSR_PINRSTF; break;
    default: break;
    }
    if (!M.jb) {
        fprintf(stderr, "stm32 model: run ended (%d) outside a run: %s\n", why, M.fault ? M.fault : "");
        __builtin_trap();
    }
    longjmp(*M.jb, why);
}

static __attribute__((noreturn, format(printf, 1, 2))) void fault(const char *fmt, ...) {
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(M.fault_text, sizeof M.fault_text, fmt, ap);
    va_end(ap);
    M.fault = M.fault_text;
    end_run(STM32_FAULT);
}

/* ---- clocks ---- */

static uint32_t pll_in_hz(void) {
    const uint32_t pllcfgr = stm32_regfile.rcc.PLLCFGR;
    return (pllcfgr & RCC_PLLCFGR_SRC_HSE ? M.cfg.hse_hz : HSI_HZ) / ((pllcfgr & 0x3F) ? (pllcfgr & 0x3F) : 1);
}

static uint32_t pll_out_hz(void) {
    const uint32_t pllcfgr = stm32_regfile.rcc.PLLCFGR;
    const uint64_t vco = (uint64_t)pll_in_hz() * ((pllcfgr >> 6) & 0x1FF);
    return (uint32_t)(vco / (2u * (((pllcfgr >> 16) & 3u) + 1u)));
}

static const char *pll_problem(void) {
    const uint32_t pllcfgr = stm32_regfile.rcc.PLLCFGR, in = pll_in_hz();
    const uint32_t m = pllcfgr & 0x3F, n = (pllcfgr >> 6) & 0x1FF;
    if (pllcfgr & RCC_PLLCFGR_SRC_HSE ? !(stm32_regfile.rcc.CR & RCC_CR_HSERDY)
                                      : !(stm32_regfile.rcc.CR & RCC_CR_HSIRDY))
        return "PLL source not ready";
    if (m < 2) return "PLLM < 2";
    if (in < 1000000u || in > 2000000u) return "VCO input outside 1-2 MHz";
    if (n < 50 || n > 432 || (uint64_t)in * n < 100000000u || (uint64_t)in * n > 432000000u)
        return "VCO outside 100-432 MHz";
    if (pll_out_hz() > 168000000u) return "PLL P output above 168 MHz";
    return NULL;
}

static uint32_t sysclk_hz(void) {
    switch ((stm32_regfile.rcc.CFGR >> 2) & 3) {
    case 1: return M.cfg.hse_hz;
    case 2: return pll_out_hz();
    default: return HSI_HZ;
    }
}

static uint32_t apb_div(uint32_t code) { return code & 4 ? 2u << (code & 3) : 1u; }

static void update_clocks(void) {
    /* Only when something it depends on changed. */
    const uint32_t key[7] = {stm32_regfile.rcc.CFGR,
                             stm32_regfile.rcc.PLLCFGR,
                             stm32_regfile.flash.ACR,
                             M.vdd_mv,
                             stm32_regfile.pwr.CR & PWR_CR_VOS,
                             M.clock_stopped,
                             M.cfg.hse_hz};
    if (!memcmp(key, M.clock_key, sizeof key)) return;
    memcpy(M.clock_key, key, sizeof key);
    const uint32_t cfgr = stm32_regfile.rcc.CFGR, hpre = (cfgr >> 4) & 0xF;
    static const uint16_t ahb[8] = {2, 4, 8, 16, 64, 128, 256, 512};
    M.hclk = M.clock_stopped ? 0 : sysclk_hz() / (hpre & 8 ? ahb[hpre & 7] : 1u);
    M.pclk1 = M.hclk / apb_div((cfgr >> 10) & 7);
    M.pclk2 = M.hclk / apb_div((cfgr >> 13) & 7);
    if (M.hclk > 168000000u) fault("HCLK %u Hz above 168 MHz", M.hclk);
    if (M.pclk1 > 42000000u) fault("PCLK1 %u Hz above 42 MHz", M.pclk1);
    if (M.pclk2 > 84000000u) fault("PCLK2 %u Hz above 84 MHz", M.pclk2);
    /* RM0090 §3.4.1, Table 10: HCLK per wait state by supply range. */
    const uint32_t step = M.vdd_mv >= 2700   ? 30000000u
                          : M.vdd_mv >= 2400 ? 24000000u
                          : M.vdd_mv >= 2100 ? 22000000u
                                             : 20000000u;
    const uint32_t need = M.hclk ? (M.hclk - 1) / step : 0, ws = stm32_regfile.flash.ACR & FLASH_ACR_LATENCY_MASK;
    if (ws < need)
        fault("FLASH_ACR LATENCY %u wait states for HCLK %u MHz at VDD %u mV: needs %u (RM0090 Table 10)", ws,
              M.hclk / 1000000u, M.vdd_mv, need);
    if (M.vdd_mv < 2100 && M.hclk > 160000000u) fault("HCLK above 160 MHz at VDD < 2.1 V");
    if (!(stm32_regfile.pwr.CR & PWR_CR_VOS) && M.hclk > 144000000u) fault("HCLK above 144 MHz at voltage scale 2");
}

uint32_t stm32_model_hclk_hz(void) { return M.hclk; }

/* ---- time ---- */

static bool flash_busy(void) { return M.flash_op != 0; }

static bool in_ram(const void *code) {
    return __start_ramfunc && (const char *)code >= __start_ramfunc && (const char *)code < __stop_ramfunc;
}

static bool table_in_ram(void) {
    return stm32_regfile.vtor != 0 && (const void *)stm32_regfile.vtor != (const void *)vector_table;
}

static void systick_tick(uint64_t dt_ns) {
    systick_t *st = &stm32_regfile.systick;
    if (!(st->CTRL & 1) || M.hclk == 0) return;
    const uint64_t hz = st->CTRL & 4 ? M.hclk : M.hclk / 8;
    M.st_acc += dt_ns * hz;
    uint64_t n = M.st_acc / 1000000000u;
    M.st_acc %= 1000000000u;
    if (n == 0) return;
    const uint64_t period = (uint64_t)(st->LOAD & 0xFFFFFF) + 1;
    uint64_t v = M.st_val, wraps;
    if (v == 0) {
        wraps = n / period;
        v = n % period ? period - n % period : 0;
    } else if (n >= v) {
        wraps = 1 + (n - v) / period;
        v = (n - v) % period ? period - (n - v) % period : 0;
    } else {
        wraps = 0;
        v -= n;
    }
    M.st_val = (uint32_t)v;
    st->VAL = M.st_val;
    if (wraps && (st->CTRL & 2)) {
        stm32_model_stats.systick_lost += (uint32_t)(wraps - (M.pend_systick ? 0 : 1));
        M.pend_systick = true;
        stm32_regfile.icsr |= SCB_ICSR_PENDSTSET;
    }
}

static uint32_t usart_baud(void) {
    const uint32_t brr = stm32_regfile.usart1.BRR & 0xFFFF;
    return brr >= 16 ? M.pclk2 / brr : 0;
}

static bool baud_ok(void) {
    const uint32_t b = usart_baud();
    return b > RN41_BAUD * 97 / 100 && b < RN41_BAUD * 103 / 100;
}

static void usart_tick(void) {
    usart_t *u = &stm32_regfile.usart1;
    const bool on = (u->CR1 & USART_CR1_UE) && (stm32_regfile.rcc.APB2ENR & RCC_APB2ENR_USART1) && M.hclk;
    /* Transmit: the shift register, then the data register into it (CTS permitting). */
    if (M.shift >= 0 && M.t_ns >= M.shift_end_ns) {
        uint8_t b = (uint8_t)M.shift;
        if (!baud_ok()) b ^= 0x5A, stm32_model_stats.uart_garbled++;
        stm32_model_stats.uart_tx_bytes++;
        if (M.uart.from_mcu) M.uart.from_mcu(M.uart.ctx, b);
        M.shift = -1;
        if (M.tdr < 0) u->SR |= USART_SR_TC;
    }
    const bool cts = !(u->CR3 & USART_CR3_CTSE) || !M.uart.clear_to_send || M.uart.clear_to_send(M.uart.ctx);
    if (M.shift < 0 && M.tdr >= 0 && on && (u->CR1 & USART_CR1_TE) && cts && usart_baud()) {
        M.shift = M.tdr;
        M.tdr = -1;
        M.shift_end_ns = M.t_ns + 10000000000ull / usart_baud();
        u->SR |= USART_SR_TXE;
    }
    /* Receive: the peer sends at 115200 Bd, one byte per 10 bit times at most. */
    if (M.t_ns >= M.rx_next_ns && M.uart.to_mcu) {
        const bool rts = !(u->CR3 & USART_CR3_RTSE) || !(u->SR & USART_SR_RXNE);
        const int b = M.uart.to_mcu(M.uart.ctx, rts);
        if (b >= 0) {
            M.rx_next_ns = M.t_ns + 10000000000ull / RN41_BAUD;
            if (on && (u->CR1 & USART_CR1_RE)) {
                uint8_t c = (uint8_t)b;
                if (!baud_ok()) c ^= 0x5A, stm32_model_stats.uart_garbled++;
                stm32_model_stats.uart_rx_bytes++;
                if (u->SR & USART_SR_RXNE) {
                    u->SR |= USART_SR_ORE;
                    stm32_model_stats.uart_overruns++;
                } else {
                    M.rx_byte = c;
                    u->SR |= USART_SR_RXNE;
                    u->DR = USART_RX(c);
                }
            }
        }
    }
}

static uint32_t pin_speed_limit_hz(const gpio_t *g, unsigned pin) {
    static const uint32_t limit[4] = {2000000u, 12500000u, 25000000u, 50000000u};
    return limit[(g->OSPEEDR >> (2 * pin)) & 3];
}

static bool pin_af(const gpio_t *g, unsigned pin, unsigned af) {
    return ((g->MODER >> (2 * pin)) & 3) == GPIO_MODE_AF && ((g->AFR[pin / 8] >> (4 * (pin % 8))) & 0xF) == af;
}

static uint32_t floating_noise(void) {
    static uint32_t x = 0x9E3779B9u;
    x ^= x << 13, x ^= x >> 17, x ^= x << 5;
    return x;
}

static void spi_tick(spi_model_t *s, int n) {
    if (s->state != SPI_SHIFTING || M.t_ns < s->done_ns) return;
    const gpio_t *g = n == 1 ? &stm32_regfile.gpioa : &stm32_regfile.gpiob;
    const unsigned sck = n == 1 ? 5 : 13, miso = n == 1 ? 6 : 14, mosi = n == 1 ? 7 : 15;
    const uint32_t pclk = n == 1 ? M.pclk2 : M.pclk1;
    stm32_spi_line_t line = {
        .sck_hz = pclk >> (((s->regs->CR1 >> SPI_CR1_BR_SHIFT) & 7) + 1),
        .mode = (uint8_t)(s->regs->CR1 & 3),
        .pin_limit_hz = pin_speed_limit_hz(g, sck) < pin_speed_limit_hz(g, mosi) ? pin_speed_limit_hz(g, sck)
                                                                                 : pin_speed_limit_hz(g, mosi),
    };
    int in = -1;
    if (!pin_af(g, sck, 5) || !pin_af(g, mosi, 5) || !pin_af(g, miso, 5)) {
        stm32_model_stats.spi_unrouted++;
    } else if (s->peer.exchange) {
        in = s->peer.exchange(s->peer.ctx, s->tx, &line);
    }
    if (in < 0) {
        const bool pulled = ((g->PUPDR >> (2 * miso)) & 3) == GPIO_PULL_UP;
        if (!pulled) stm32_model_stats.spi_floating_reads++;
        in = pulled ? 0xFF : (int)(floating_noise() & 0xFF);
    }
    s->regs->DR = (uint32_t)in;
    s->regs->SR |= SPI_SR_RXNE | SPI_SR_TXE;
    s->state = SPI_WAIT_READ;
    s->ready_poll = M.polls;
}

static const uint32_t pvd_mv[8] = {2000, 2100, 2300, 2500, 2600, 2700, 2800, 2900}; /* PLS, DS8626 (nominal) */
static const uint32_t bor_mv[4] = {1700, 2100, 2400, 2700}; /* off (PDR), levels 1–3 (nominal) */

static int bor_level_of(uint32_t optcr) {
    switch ((optcr >> 2) & 3) {
    case 0: return 3;
    case 1: return 2;
    case 2: return 1;
    default: return 0;
    }
}

/* The option bytes are loaded at reset: a new BOR level applies from the next one. */
int stm32_model_bor_level(void) { return bor_level_of(M.optcr); }

static void pwr_tick(void) {
    pwr_t *p = &stm32_regfile.pwr;
    const bool low = (p->CR & PWR_CR_PVDE) && M.vdd_mv < pvd_mv[(p->CR >> PWR_CR_PLS_SHIFT) & 7];
    p->CSR = (p->CSR & ~PWR_CSR_PVDO) | (low ? PWR_CSR_PVDO : 0);
    M.pwr_shadow.CSR = p->CSR;
}

static unsigned adc_sample_cycles(unsigned ch) {
    static const uint16_t cycles[8] = {3, 15, 28, 56, 84, 112, 144, 480};
    const adc_t *a = &stm32_regfile.adc1;
    return cycles[ch >= 10 ? (a->SMPR1 >> (3 * (ch - 10))) & 7 : (a->SMPR2 >> (3 * ch)) & 7];
}

static uint32_t adc_clock_hz(void) {
    return M.pclk2 / (2u * (((stm32_regfile.adc.CCR >> ADC_CCR_ADCPRE_SHIFT) & 3u) + 1u));
}

static void adc_tick(uint64_t dt_ns) {
    adc_t *a = &stm32_regfile.adc1;
    if (a->CR2 & ADC_CR2_ADON) stm32_model_stats.adc_on_ns += dt_ns;
    if (!M.converting || M.t_ns < M.conv_end_ns) return;
    M.converting = false;
    uint32_t raw = 0;
    const unsigned ch = M.conv_channel;
    const double sample_us = adc_sample_cycles(ch) * 1e6 / adc_clock_hz();
    const bool settled = M.conv_start_ns >= M.adon_ns + 3000u; /* tSTAB */
    if (!settled) {
        stm32_model_stats.adc_unsettled++;
    } else if (ch == ADC_CHANNEL_VREFINT) {
        /* DS8626: VREFINT needs its start-up time after TSVREFE and ≥ 10 µs of sampling. */
        if ((stm32_regfile.adc.CCR & ADC_CCR_TSVREFE) && M.conv_start_ns >= M.tsvrefe_ns + 10000u && sample_us >= 10.0)
            raw = (uint32_t)((uint64_t)M.cfg.vrefint_mv * 4095u / M.vdda_mv);
        else stm32_model_stats.adc_unsettled++;
    } else if (ch >= 10 && ch < 16 && ((stm32_regfile.gpioc.MODER >> (2 * (ch - 10))) & 3) == GPIO_MODE_ANALOG) {
        const uint64_t v = (uint64_t)M.analog_mv[ch] * 4095u / M.vdda_mv;
        raw = v > 4095 ? 4095 : (uint32_t)v;
    }
    a->DR = raw;
    a->SR |= ADC_SR_EOC;
    stm32_model_stats.adc_conversions++;
}

static void iwdg_tick(uint64_t dt_ns) {
    if (!M.iwdg_running) return;
    const uint64_t hz = M.cfg.lsi_hz / (4u << (M.iwdg_pr & 7 ? (M.iwdg_pr > 6 ? 6 : M.iwdg_pr) : 0));
    M.iwdg_acc += dt_ns * hz;
    const uint64_t n = M.iwdg_acc / 1000000000u;
    M.iwdg_acc %= 1000000000u;
    if (n >= M.iwdg_counter) end_run(STM32_RESET_WATCHDOG);
    M.iwdg_counter -= (uint32_t)n;
    if (M.iwdg_update_until && M.t_ns >= M.iwdg_update_until) {
        stm32_regfile.iwdg.SR = 0;
        M.iwdg_update_until = 0;
    }
}

static void dcache_invalidate(void) { memset(M.dcache, 0, sizeof M.dcache); }

static void flash_tick(void) {
    if (!M.flash_op || M.t_ns < M.flash_busy_until) return;
    if (M.flash_op == 1) {
        memset(M.flash[M.erase_sector - 10], 0xFF, sizeof M.flash[0]);
        if (M.vdd_mv < 2700)
            for (size_t i = 0; i < WATCH_BYTES; i += 7) M.flash[M.erase_sector - 10][i] = (uint8_t)floating_noise();
        stm32_model_stats.erases++;
    } else if (M.flash_op == 3) {
        M.optcr_pending &= ~(FLASH_OPTCR_OPTSTRT | FLASH_OPTCR_OPTLOCK);
        M.optcr = M.optcr_pending | FLASH_OPTCR_OPTLOCK;
        stm32_model_stats.option_byte_writes++;
        stm32_regfile.flash.OPTCR &= ~FLASH_OPTCR_OPTSTRT;
    }
    for (int s = 0; s < 2; s++) memcpy(stm32_regfile.flash_slots[s], M.flash[s], WATCH_BYTES);
    M.flash_op = 0;
    M.flash_sr &= ~FLASH_SR_BSY;
    stm32_regfile.flash.SR = M.flash_sr;
    stm32_regfile.flash.CR &= ~FLASH_CR_STRT;
}

static void rcc_tick(void) {
    rcc_t *r = &stm32_regfile.rcc;
    if (M.hse_ready_ns && M.t_ns >= M.hse_ready_ns) r->CR |= RCC_CR_HSERDY, M.hse_ready_ns = 0;
    if (M.pll_ready_ns && M.t_ns >= M.pll_ready_ns) r->CR |= RCC_CR_PLLRDY, M.pll_ready_ns = 0;
    if (M.lsi_ready_ns && M.t_ns >= M.lsi_ready_ns) r->CSR |= 2u, M.lsi_ready_ns = 0;
    /* SW → SWS once the source is ready. */
    const uint32_t sw = r->CFGR & 3, sws = (r->CFGR >> 2) & 3;
    if (sw != sws) {
        const bool ready = sw == 0   ? (r->CR & RCC_CR_HSIRDY)
                           : sw == 1 ? (r->CR & RCC_CR_HSERDY)
                                     : (r->CR & RCC_CR_PLLRDY);
        if (ready && sw != 3) r->CFGR = (r->CFGR & ~RCC_CFGR_SWS_MASK) | (sw << 2);
    }
    M.rcc_shadow = *r;
    update_clocks();
}

/* Move time on by dt. With the CPU stalled no interrupt runs. */
static void tick(uint64_t dt_ns) {
    M.t_ns += dt_ns;
    stm32_model_stats.ticks++;
    if (M.vdd_mv < bor_mv[M.bor_active]) end_run(STM32_RESET_BROWNOUT);
    rcc_tick();
    systick_tick(dt_ns);
    usart_tick();
    spi_tick(&M.spi[0], 1);
    spi_tick(&M.spi[1], 2);
    adc_tick(dt_ns);
    flash_tick();
    pwr_tick();
    iwdg_tick(dt_ns);
}

/* The CPU fetches from a busy flash: nothing runs until the operation ends. */
static void stall(void) {
    const uint64_t t0 = M.t_ns;
    stm32_model_stats.flash_stalls++;
    while (flash_busy()) tick(IDLE_QUANTUM_NS);
    stm32_model_stats.flash_stall_ns += M.t_ns - t0;
}

/* ---- what the firmware wrote ---- */

static bool clock_on(uint32_t enr, uint32_t bit, const void *regs, void *shadow, size_t n) {
    if (enr & bit) return true;
    if (memcmp(regs, shadow, n)) {
        stm32_model_stats.unclocked_writes++;
        memcpy((void *)regs, shadow, n);
    }
    return false;
}

static void observe_rcc(void) {
    rcc_t *r = &stm32_regfile.rcc, *o = &M.rcc_shadow;
    if (r->CSR & RCC_CSR_RMVF) r->CSR &= ~0xFF000000u;
    if (r->CIR & RCC_CIR_CSSC) r->CIR &= ~(RCC_CIR_CSSC | RCC_CIR_CSSF);
    const uint32_t cr = r->CR;
    if ((cr & RCC_CR_HSEON) && !(o->CR & RCC_CR_HSEON) && M.cfg.hse_hz && !M.hse_failed)
        M.hse_ready_ns = M.t_ns + HSE_STARTUP_NS;
    if (!(cr & RCC_CR_HSEON)) r->CR &= ~RCC_CR_HSERDY, M.hse_ready_ns = 0;
    if ((o->CR & RCC_CR_PLLON) && r->PLLCFGR != o->PLLCFGR) r->PLLCFGR = o->PLLCFGR; /* locked while on */
    if ((cr & RCC_CR_PLLON) && !(o->CR & RCC_CR_PLLON)) {
        const char *why = pll_problem();
        if (why) stm32_model_stats.pll_refused++;
        else M.pll_ready_ns = M.t_ns + PLL_LOCK_NS;
    }
    if (!(cr & RCC_CR_PLLON)) {
        if (((r->CFGR >> 2) & 3) == 2) r->CR |= RCC_CR_PLLON; /* the system clock cannot be stopped */
        else r->CR &= ~RCC_CR_PLLRDY, M.pll_ready_ns = 0;
    }
    if ((r->CSR & RCC_CSR_LSION) && !(r->CSR & 2u) && !M.lsi_ready_ns) M.lsi_ready_ns = M.t_ns + LSI_STARTUP_NS;
    M.rcc_shadow = *r;
}

static void cs_edges(void) {
    const gpio_t *b = &stm32_regfile.gpiob;
    static const unsigned pins[3] = {0, 1, 12};
    for (int i = 0; i < 3; i++) {
        const unsigned p = pins[i];
        const bool out = ((b->MODER >> (2 * p)) & 3) == GPIO_MODE_OUT;
        const uint16_t level = out && !(b->ODR & (1u << p)) ? 0 : 1;
        if (level == ((M.cs_level >> p) & 1)) continue;
        M.cs_level = (uint16_t)((M.cs_level & ~(1u << p)) | (level << p));
        stm32_spi_peer_t *peer = &M.spi[p == 12 ? 1 : 0].peer;
        if (peer->select) peer->select(peer->ctx, p, level == 0);
    }
}

static void observe_gpio(void) {
    static const uint32_t en[3] = {RCC_AHB1ENR_GPIOA, RCC_AHB1ENR_GPIOB, RCC_AHB1ENR_GPIOC};
    gpio_t *ports[3] = {&stm32_regfile.gpioa, &stm32_regfile.gpiob, &stm32_regfile.gpioc};
    for (int i = 0; i < 3; i++) {
        gpio_t *g = ports[i], *o = &M.gpio_shadow[i];
        if (!clock_on(stm32_regfile.rcc.AHB1ENR, en[i], g, o, sizeof *g)) continue;
        if (g->BSRR) {
            M.quiet = 0;
            g->ODR = (g->ODR & ~(g->BSRR >> 16)) | (g->BSRR & 0xFFFF);
            g->BSRR = 0;
        }
        if (i == 1 && g->MODER != o->MODER)
            for (unsigned p = 0; p < 16; p++) {
                const bool was_out = ((o->MODER >> (2 * p)) & 3) == GPIO_MODE_OUT;
                const bool is_out = ((g->MODER >> (2 * p)) & 3) == GPIO_MODE_OUT;
                if ((p == 0 || p == 1 || p == 12) && is_out && !was_out && !(g->ODR & (1u << p)))
                    stm32_model_stats.cs_glitches++;
            }
        if (i == 2 || memcmp(g, o, sizeof *g)) { /* the firmware reads port C's inputs */
            uint32_t idr = 0;
            const uint32_t noise = floating_noise(); /* what floating inputs read this time */
            for (unsigned p = 0; p < 16; p++) {
                const unsigned mode = (g->MODER >> (2 * p)) & 3, pull = (g->PUPDR >> (2 * p)) & 3;
                int level = mode == GPIO_MODE_OUT ? (int)((g->ODR >> p) & 1) : M.input[i][p];
                if (level < 0) level = pull == GPIO_PULL_UP ? 1 : pull == GPIO_PULL_DOWN ? 0 : (int)((noise >> p) & 1);
                idr |= (uint32_t)level << p;
            }
            g->IDR = idr;
        }
        *o = *g;
    }
    cs_edges();
}

static void observe_usart(void) {
    usart_t *u = &stm32_regfile.usart1;
    if (!clock_on(stm32_regfile.rcc.APB2ENR, RCC_APB2ENR_USART1, u, &M.usart_shadow, sizeof *u)) return;
    if (u->DR < 0x100) { /* the firmware wrote a byte to send */
        M.quiet = 0;
        M.tdr = (int)u->DR;
        u->SR &= ~(USART_SR_TXE | USART_SR_TC);
        u->DR = u->SR & USART_SR_RXNE ? USART_RX(M.rx_byte) : USART_EMPTY;
    }
    M.usart_shadow = *u;
}

static void observe_spi(spi_model_t *s, uint32_t enr, uint32_t bit) {
    spi_t *r = s->regs;
    if (!clock_on(enr, bit, r, &s->shadow, sizeof *r)) return;
    if (s->state == SPI_WAIT_READ && M.polls > s->ready_poll) { /* the HAL read DR right after RXNE */
        r->SR &= ~SPI_SR_RXNE;
        r->DR = SPI_IDLE;
        s->state = SPI_WAIT_WRITE;
    } else if (s->state == SPI_WAIT_WRITE && r->DR != SPI_IDLE) {
        M.quiet = 0;
        const uint32_t cr1 = r->CR1;
        if ((cr1 & SPI_CR1_SPE) && (cr1 & SPI_CR1_MSTR) && (cr1 & SPI_CR1_SSM) && (cr1 & SPI_CR1_SSI)) {
            s->tx = (uint8_t)r->DR;
            const uint32_t pclk = s == &M.spi[0] ? M.pclk2 : M.pclk1;
            const uint32_t sck = pclk >> (((cr1 >> SPI_CR1_BR_SHIFT) & 7) + 1);
            s->done_ns = M.t_ns + (sck ? 8000000000ull / sck : 0);
            s->state = SPI_SHIFTING;
        }
        r->DR = SPI_IDLE;
    }
    s->shadow = *r;
}

static void observe_flash(void) {
    flash_t *f = &stm32_regfile.flash;
    /* Keys: KEY1 then KEY2 unlocks FLASH_CR; a wrong key locks it until reset (§3.5.1). */
    if (f->KEYR || f->OPTKEYR) M.quiet = 0;
    if (f->KEYR) {
        if (f->KEYR == FLASH_KEY1 && M.key_step == 0) M.key_step = 1;
        else if (f->KEYR == FLASH_KEY2 && M.key_step == 1 && !M.keys_dead)
            M.cr_locked = false, M.key_step = 0, f->CR &= ~FLASH_CR_LOCK;
        else M.keys_dead = true;
        f->KEYR = 0;
    }
    if (f->OPTKEYR) {
        if (f->OPTKEYR == FLASH_OPTKEY1 && M.optkey_step == 0) M.optkey_step = 1;
        else if (f->OPTKEYR == FLASH_OPTKEY2 && M.optkey_step == 1)
            M.opt_locked = false, M.optkey_step = 0, f->OPTCR &= ~FLASH_OPTCR_OPTLOCK;
        f->OPTKEYR = 0;
    }
    /* SR: the error bits are write-1-to-clear. */
    if (f->SR != M.flash_sr) M.flash_sr &= ~(f->SR & FLASH_SR_ERRORS);
    if (M.cr_locked && f->CR != FLASH_CR_LOCK) f->CR = FLASH_CR_LOCK;
    if (f->CR & FLASH_CR_LOCK) M.cr_locked = true;
    /* Cache reset pulses (only with the cache off, §3.4.2). */
    if ((f->ACR & FLASH_ACR_DCRST) && !(f->ACR & FLASH_ACR_DCEN))
        dcache_invalidate(), stm32_model_stats.dcache_resets++;
    const bool x32_ok = M.vdd_mv >= 2700;
    if ((f->CR & FLASH_CR_STRT) && !M.flash_op && !M.cr_locked) {
        if (f->CR & FLASH_CR_SER) {
            const int sector = (int)((f->CR >> FLASH_CR_SNB_SHIFT) & 0xF);
            if (sector != 10 && sector != 11) fault("erase of flash sector %d: the program", sector);
            if ((f->CR & (3u << 8)) == FLASH_CR_PSIZE_32 && !x32_ok) stm32_model_stats.low_voltage_flash_ops++;
            M.flash_op = 1;
            M.erase_sector = sector;
            M.flash_busy_until = M.t_ns + (uint64_t)M.cfg.erase_ms * 1000000u;
            M.flash_sr |= FLASH_SR_BSY;
        }
    }
    /* Programming: a word stored into a slot (the first WATCH_BYTES of each are watched, while PG
     * is set and once after). */
    const bool pg = f->CR & FLASH_CR_PG, look = pg || M.pg_was_set;
    M.pg_was_set = pg;
    for (int s = 0; s < 2 && look; s++) {
        uint8_t *cpu = stm32_regfile.flash_slots[s];
        if (!memcmp(cpu, M.flash[s], WATCH_BYTES)) continue;
        for (size_t i = 0; i < WATCH_BYTES; i += 4) {
            if (!memcmp(cpu + i, M.flash[s] + i, 4)) continue;
            if ((f->CR & FLASH_CR_PG) && !M.cr_locked && !M.flash_op && (f->CR & (3u << 8)) == FLASH_CR_PSIZE_32) {
                if (!x32_ok) stm32_model_stats.low_voltage_flash_ops++;
                for (int k = 0; k < 4; k++) M.flash[s][i + k] &= cpu[i + k];
                stm32_model_stats.programs++;
                M.flash_op = 2;
                M.flash_busy_until = M.t_ns + FLASH_PROGRAM_NS;
                M.flash_sr |= FLASH_SR_BSY;
            } else {
                M.flash_sr |= 1u << 7; /* PGSERR */
                stm32_model_stats.program_errors++;
            }
            memcpy(cpu + i, M.flash[s] + i, 4);
        }
    }
    /* Option bytes. */
    if (M.opt_locked) {
        f->OPTCR = M.optcr;
    } else if ((f->OPTCR & FLASH_OPTCR_OPTSTRT) && !M.flash_op) {
        if ((f->OPTCR & 0xFF00u) != (M.optcr & 0xFF00u)) fault("option bytes: read protection (RDP) changed");
        if ((f->OPTCR & 0x0FFF0000u) != (M.optcr & 0x0FFF0000u)) fault("option bytes: write protection changed");
        M.optcr_pending = f->OPTCR;
        M.flash_op = 3;
        M.flash_busy_until = M.t_ns + OPTION_PROGRAM_NS;
        M.flash_sr |= FLASH_SR_BSY;
    } else if (f->OPTCR & FLASH_OPTCR_OPTLOCK) {
        M.opt_locked = true;
    }
    f->SR = M.flash_sr;
}

static void observe_pwr_adc(void) {
    pwr_t *p = &stm32_regfile.pwr;
    clock_on(stm32_regfile.rcc.APB1ENR, RCC_APB1ENR_PWR, p, &M.pwr_shadow, sizeof *p);
    M.pwr_shadow = *p;
    adc_t *a = &stm32_regfile.adc1;
    const bool a_on = clock_on(stm32_regfile.rcc.APB2ENR, RCC_APB2ENR_ADC1, a, &M.adc_shadow, sizeof *a);
    clock_on(stm32_regfile.rcc.APB2ENR, RCC_APB2ENR_ADC1, &stm32_regfile.adc, &M.adcc_shadow, sizeof M.adcc_shadow);
    if ((stm32_regfile.adc.CCR & ADC_CCR_TSVREFE) && !(M.adcc_shadow.CCR & ADC_CCR_TSVREFE)) M.tsvrefe_ns = M.t_ns;
    M.adcc_shadow = stm32_regfile.adc;
    if (!a_on) return;
    if ((a->CR2 & ADC_CR2_ADON) && !(M.adc_shadow.CR2 & ADC_CR2_ADON)) M.adon_ns = M.t_ns;
    if ((a->CR2 & ADC_CR2_SWSTART) && (a->CR2 & ADC_CR2_ADON) && !M.converting) {
        M.quiet = 0;
        const uint32_t adcclk = adc_clock_hz();
        if (adcclk > 36000000u) fault("ADCCLK %u Hz above 36 MHz", adcclk);
        M.conv_channel = a->SQR3 & 0x1F;
        M.conv_start_ns = M.t_ns;
        M.conv_end_ns = M.t_ns + (uint64_t)(adc_sample_cycles(M.conv_channel) + 12u) * 1000000000u / adcclk;
        M.converting = true;
        a->SR &= ~ADC_SR_EOC;
    }
    a->CR2 &= ~ADC_CR2_SWSTART;
    M.adc_shadow = *a;
}

static void observe_iwdg(void) {
    iwdg_t *w = &stm32_regfile.iwdg;
    /* PR and RLR first: they were written before the key that ends the sequence. */
    if ((w->PR & 7) != M.iwdg_pr || (w->RLR & 0xFFF) != M.iwdg_rlr) {
        M.quiet = 0;
        if (M.iwdg_unlocked) {
            w->SR |= ((w->PR & 7) != M.iwdg_pr ? IWDG_SR_PVU : 0) | ((w->RLR & 0xFFF) != M.iwdg_rlr ? IWDG_SR_RVU : 0);
            M.iwdg_pr = w->PR & 7;
            M.iwdg_rlr = w->RLR & 0xFFF;
            /* The update crosses into the LSI domain: a few LSI cycles, never without the LSI. */
            M.iwdg_update_until = (stm32_regfile.rcc.CSR & 2u) ? M.t_ns + 5u * 1000000000ull / M.cfg.lsi_hz : 0;
        } else {
            w->PR = M.iwdg_pr, w->RLR = M.iwdg_rlr;
        }
    }
    if ((w->SR & 3) && !M.iwdg_update_until && (stm32_regfile.rcc.CSR & 2u))
        M.iwdg_update_until = M.t_ns + 5u * 1000000000ull / M.cfg.lsi_hz;
    if (w->KR) M.quiet = 0;
    switch (w->KR & 0xFFFF) {
    case IWDG_KEY_START:
        if (!M.iwdg_running) M.iwdg_counter = M.iwdg_rlr;
        M.iwdg_running = true;
        stm32_regfile.rcc.CSR |= RCC_CSR_LSION | 2u; /* the IWDG starts the LSI */
        M.iwdg_unlocked = false;
        break;
    case IWDG_KEY_RELOAD:
        M.iwdg_counter = M.iwdg_rlr;
        stm32_model_stats.iwdg_refreshes++;
        M.iwdg_unlocked = false;
        break;
    case IWDG_KEY_UNLOCK: M.iwdg_unlocked = true; break;
    case 0: break;
    default: M.iwdg_unlocked = false; break;
    }
    w->KR = 0;
}

static void observe_core(void) {
    systick_t *st = &stm32_regfile.systick;
    if (st->VAL != M.st_val) M.st_val = 0, st->VAL = 0; /* any write clears it */
    if ((stm32_regfile.aircr >> 16) == 0x05FAu && (stm32_regfile.aircr & 4u)) end_run(STM32_RESET_SOFTWARE);
}

static void observe(void) {
    observe_rcc();
    observe_gpio();
    observe_usart();
    observe_spi(&M.spi[0], stm32_regfile.rcc.APB2ENR, RCC_APB2ENR_SPI1);
    observe_spi(&M.spi[1], stm32_regfile.rcc.APB1ENR, RCC_APB1ENR_SPI2);
    observe_flash();
    observe_pwr_adc();
    observe_iwdg();
    observe_core();
    update_clocks();
}

/* ---- interrupts ---- */

static vector_t vector(unsigned exc) {
    const vector_t *table = stm32_regfile.vtor ? (const vector_t *)stm32_regfile.vtor : vector_table;
    return table[exc];
}

static void run_handler(unsigned exc) {
    const vector_t h = vector(exc);
    if (!h || h == Default_Handler) fault("exception %u goes to Default_Handler, which spins forever", exc);
    /* While the flash is busy the vector fetch and the handler's code must come from SRAM. */
    if (flash_busy() && !(table_in_ram() && in_ram((const void *)h))) stall();
    M.in_isr = true;
    h();
    M.in_isr = false;
    observe();
}

/* ICER is write-one-to-clear: what the firmware wrote there leaves ISER. */
static void observe_nvic(void) {
    for (unsigned i = 0; i < 8; i++) {
        stm32_regfile.nvic_iser[i] &= ~stm32_regfile.nvic_icer[i];
        stm32_regfile.nvic_icer[i] = 0;
    }
}

static bool usart_irq_enabled(void) { return stm32_regfile.nvic_iser[IRQ_USART1 / 32] & (1u << (IRQ_USART1 % 32)); }

static bool usart_irq(void) {
    const usart_t *u = &stm32_regfile.usart1;
    observe_nvic();
    if (!usart_irq_enabled()) return false;
    return ((u->CR1 & USART_CR1_RXNEIE) && (u->SR & (USART_SR_RXNE | USART_SR_ORE))) ||
           ((u->CR1 & USART_CR1_TXEIE) && (u->SR & USART_SR_TXE));
}

/* Take one pending interrupt, if any can run now; true if one ran. */
static bool dispatch(void) {
    if (M.in_isr) return false;
    if (M.pend_nmi) {
        M.pend_nmi = false;
        run_handler(EXC_NMI);
        return true;
    }
    if (M.primask) return false;
    if (M.pend_systick) {
        M.pend_systick = false;
        stm32_regfile.icsr &= ~SCB_ICSR_PENDSTSET;
        /* The counter reads 0 for one clock and reloads on the next, long before the handler's
         * first instruction (exception entry takes 12 cycles, PM0214 §2.3.7): a time base that
         * reads the ms count and VAL must never see the count already incremented with VAL 0. */
        if (M.st_val == 0) M.st_val = stm32_regfile.systick.VAL = stm32_regfile.systick.LOAD & 0xFFFFFF;
        run_handler(EXC_SYSTICK);
        return true;
    }
    if (usart_irq()) {
        run_handler(EXC_USART1);
        usart_t *u = &stm32_regfile.usart1;
        observe_nvic();
        /* The handler read SR then DR, unless it held its interrupt off to leave the byte in DR
         * (its receive ring full). */
        if (usart_irq_enabled() && (u->SR & (USART_SR_RXNE | USART_SR_ORE))) {
            u->SR &= ~(USART_SR_RXNE | USART_SR_ORE);
            if (u->DR >= 0x100) u->DR = USART_EMPTY;
        }
        return true;
    }
    return false;
}

/* ---- the firmware's entry points into the model ---- */

void stm32_model_poll(void) {
    const void *caller = __builtin_return_address(0);
    M.polls++;
    stm32_model_stats.polls++;
    if (M.clock_stopped) { /* the CPU is stopped: only the LSI-clocked watchdog can end this */
        while (M.iwdg_running) tick(1000000u);
        end_run(STM32_CLOCK_STOPPED);
    }
    observe();
    if (flash_busy() && !in_ram(caller)) stall();
    ++M.quiet;
    tick(M.quiet > 4096 ? 10u * IDLE_QUANTUM_NS : M.quiet > 64 ? IDLE_QUANTUM_NS : QUANTUM_NS);
    dispatch();
}

void stm32_model_irq_enable(void) { M.primask = false; }

void stm32_model_wfi(void) {
    observe();
    if (flash_busy()) stall();
    while (M.t_ns < M.run_end_ns) {
        if (dispatch()) return;
        tick(WFI_QUANTUM_NS);
    }
}

__attribute__((noreturn)) void stm32_model_halt(void) {
    for (;;) stm32_model_poll();
}

void stm32_model_flash_read(void *dst, uintptr_t addr, size_t n) {
    uint8_t *out = dst;
    for (size_t i = 0; i < n; i++) {
        const uintptr_t a = addr + i;
        int slot = -1;
        for (int s = 0; s < 2; s++)
            if (a >= (uintptr_t)stm32_regfile.flash_slots[s] && a < (uintptr_t)stm32_regfile.flash_slots[s] + 0x20000u)
                slot = s;
        if (slot < 0) fault("flash read outside the calibration slots");
        const size_t off = a - (uintptr_t)stm32_regfile.flash_slots[slot];
        if (!(stm32_regfile.flash.ACR & FLASH_ACR_DCEN)) {
            out[i] = M.flash[slot][off];
            continue;
        }
        /* The ART data cache: 8 lines of 128 bits, least recently used replaced. Tagged by the
         * line's flash address (slot and offset; 0 = empty). */
        const uintptr_t line = ((uintptr_t)slot << 20 | (off & ~(size_t)15)) + 1;
        int hit = -1, lru = 0;
        for (int k = 0; k < 8; k++) {
            if (M.dcache[k].line == line) hit = k;
            if (M.dcache[k].used < M.dcache[lru].used) lru = k;
        }
        if (hit < 0) {
            hit = lru;
            M.dcache[hit].line = line;
            memcpy(M.dcache[hit].data, M.flash[slot] + (off & ~(size_t)15), 16);
        }
        M.dcache[hit].used = ++M.dcache_clock;
        out[i] = M.dcache[hit].data[off & 15];
    }
}

/* ---- the test's side ---- */

static void reset_registers(void) {
    stm32_regfile_t *r = &stm32_regfile;
    uint8_t keep[2][WATCH_BYTES];
    for (int s = 0; s < 2; s++) memcpy(keep[s], M.flash[s], WATCH_BYTES);
    memset((uint8_t *)r, 0, offsetof(stm32_regfile_t, uid));
    r->rcc.CR = 0x00004083u; /* HSION, HSIRDY, HSITRIM 16, a factory HSICAL */
    r->rcc.PLLCFGR = 0x24003010u;
    r->rcc.AHB1ENR = 0x00100000u; /* CCM data RAM */
    r->rcc.CSR = M.csr_flags;
    r->gpioa.MODER = 0xA8000000u, r->gpioa.OSPEEDR = 0x0C000000u, r->gpioa.PUPDR = 0x64000000u;
    r->gpiob.MODER = 0x00000280u, r->gpiob.OSPEEDR = 0x000000C0u, r->gpiob.PUPDR = 0x00000100u;
    r->usart1.SR = USART_SR_TXE | USART_SR_TC;
    r->usart1.DR = USART_EMPTY;
    r->spi1.SR = r->spi2.SR = SPI_SR_TXE;
    r->spi1.CRCPR = r->spi2.CRCPR = 7;
    r->spi1.DR = r->spi2.DR = SPI_IDLE;
    r->flash.CR = FLASH_CR_LOCK;
    r->flash.OPTCR = M.optcr;
    M.bor_active = bor_level_of(M.optcr);
    r->pwr.CR = PWR_CR_VOS;
    r->iwdg.RLR = 0xFFF;
    r->aircr = 0xFA050000u;
    memcpy(r->uid, M.cfg.uid, 12);
    r->vrefint_cal = (uint16_t)((M.cfg.vrefint_mv * 4095u + 1650u) / 3300u); /* read at VDDA = 3.3 V, 30 °C */
    for (int s = 0; s < 2; s++) memcpy(r->flash_slots[s], keep[s], WATCH_BYTES);

    M.fault = NULL;
    M.primask = M.in_isr = false;
    M.hse_ready_ns = M.pll_ready_ns = M.lsi_ready_ns = 0;
    M.clock_stopped = false;
    M.rcc_shadow = r->rcc;
    M.st_acc = 0, M.st_val = 0;
    M.pend_systick = M.pend_nmi = false;
    M.gpio_shadow[0] = r->gpioa, M.gpio_shadow[1] = r->gpiob, M.gpio_shadow[2] = r->gpioc;
    M.cs_level = 0xFFFF;
    M.usart_shadow = r->usart1;
    M.tdr = M.shift = -1;
    M.rx_next_ns = 0;
    M.spi[0].regs = &r->spi1, M.spi[1].regs = &r->spi2;
    for (int i = 0; i < 2; i++) M.spi[i].state = SPI_WAIT_WRITE, M.spi[i].shadow = *M.spi[i].regs;
    M.cr_locked = M.opt_locked = true;
    M.keys_dead = false;
    M.key_step = M.optkey_step = 0;
    M.flash_sr = 0, M.flash_op = 0;
    dcache_invalidate();
    M.pwr_shadow = r->pwr, M.adc_shadow = r->adc1, M.adcc_shadow = r->adc;
    M.converting = false;
    M.adon_ns = M.tsvrefe_ns = 0;
    M.iwdg_running = M.iwdg_unlocked = false;
    M.iwdg_pr = 0, M.iwdg_rlr = 0xFFF, M.iwdg_acc = 0, M.iwdg_update_until = 0;
    M.quiet = 0;
    update_clocks();
}

void stm32_model_power_on(const stm32_model_config_t *config) {
    stm32_spi_peer_t spi[2] = {M.spi[0].peer, M.spi[1].peer};
    stm32_uart_peer_t uart = M.uart;
    uint32_t vdd = M.vdd_mv ? M.vdd_mv : 3300, vdda = M.vdda_mv ? M.vdda_mv : 3300;
    memset(&M, 0, sizeof M);
    M.spi[0].peer = spi[0], M.spi[1].peer = spi[1], M.uart = uart;
    M.vdd_mv = vdd, M.vdda_mv = vdda;
    memset(&stm32_model_stats, 0, sizeof stm32_model_stats);
    M.cfg = *config;
    if (!M.cfg.lsi_hz) M.cfg.lsi_hz = 32000;
    if (!M.cfg.vrefint_mv) M.cfg.vrefint_mv = 1210;
    memset(M.flash, 0xFF, sizeof M.flash);
    M.optcr = 0x0FFFAAEDu; /* as shipped: no write protection, RDP level 0, BOR off (RM0090 §3.9.6) */
    M.csr_flags = RCC_CSR_PORRSTF | RCC_CSR_PINRSTF | RCC_CSR_BORRSTF;
    for (int p = 0; p < 3; p++)
        for (int i = 0; i < 16; i++) M.input[p][i] = -1;
    reset_registers();
}

static stm32_event_t run(void (*body)(uint64_t), uint64_t arg) {
    jmp_buf jb, *outer = M.jb;
    M.jb = &jb;
    const int r = setjmp(jb);
    if (r == 0) body(arg);
    M.jb = outer;
    return (stm32_event_t)r;
}

static void boot_body(uint64_t unused) {
    (void)unused;
    M.run_end_ns = UINT64_MAX;
    fw_init();
}

static void run_body(uint64_t us) {
    M.run_end_ns = M.t_ns + us * 1000u;
    while (M.t_ns < M.run_end_ns) fw_step();
}

static void hang_body(uint64_t us) {
    const uint64_t end = M.t_ns + us * 1000u;
    while (M.t_ns < end) stm32_model_poll();
}

stm32_event_t stm32_model_boot(void) {
    reset_registers();
    return run(boot_body, 0);
}

static void settle_body(uint64_t unused) {
    (void)unused;
    observe();
}

stm32_event_t stm32_model_run_us(uint64_t us) {
    stm32_event_t e = run(run_body, us);
    return e == STM32_RUNNING ? run(settle_body, 0) : e; /* the writes since the last poll applied */
}
stm32_event_t stm32_model_hang_us(uint64_t us) { return run(hang_body, us); }

const char *stm32_model_fault(void) { return M.fault; }
uint64_t stm32_model_time_ns(void) { return M.t_ns; }
uint32_t stm32_model_reset_flags(void) { return stm32_regfile.rcc.CSR & 0xFE000000u; }
const uint8_t *stm32_model_flash_slot(unsigned slot) { return M.flash[slot]; }

void stm32_model_attach_spi(int n, stm32_spi_peer_t peer) { M.spi[n - 1].peer = peer; }
void stm32_model_attach_uart(stm32_uart_peer_t peer) { M.uart = peer; }

void stm32_model_set_supply(uint32_t vdd_mv, uint32_t vdda_mv) {
    M.vdd_mv = vdd_mv, M.vdda_mv = vdda_mv;
    M.clock_key[3] = 0; /* the wait-state check again, at the next look */
}
void stm32_model_set_analog(unsigned channel, uint32_t mv) {
    if (channel < 19) M.analog_mv[channel] = mv;
}
void stm32_model_set_input(char port, unsigned pin, int level) {
    if (port >= 'A' && port <= 'C' && pin < 16) M.input[port - 'A'][pin] = level;
}

void stm32_model_fail_hse(void) {
    rcc_t *r = &stm32_regfile.rcc;
    M.hse_failed = true;
    const bool hse_in_use =
        ((r->CFGR >> 2) & 3) == 1 || (((r->CFGR >> 2) & 3) == 2 && (r->PLLCFGR & RCC_PLLCFGR_SRC_HSE));
    if (r->CR & RCC_CR_CSSON) {
        /* §7.2.7: HSE off, the system clock to HSI (and the PLL off if it ran on HSE), CSSF, NMI. */
        r->CR &= ~(RCC_CR_HSEON | RCC_CR_HSERDY | RCC_CR_CSSON);
        if (hse_in_use) {
            r->CFGR &= ~(RCC_CFGR_SW_MASK | RCC_CFGR_SWS_MASK);
            if (r->PLLCFGR & RCC_PLLCFGR_SRC_HSE) r->CR &= ~(RCC_CR_PLLON | RCC_CR_PLLRDY);
        }
        r->CIR |= RCC_CIR_CSSF;
        M.pend_nmi = true;
    } else {
        r->CR &= ~RCC_CR_HSERDY;
        if (hse_in_use) M.clock_stopped = true;
    }
    M.rcc_shadow = *r;
}
