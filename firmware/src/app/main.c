/* The firmware's entry point on the STM32F405 (hardware build) and in QEMU netduinoplus2
 * (simulated-sensor build, FW_SIMULATED): bring up the hardware layer, then run the device
 * loop forever. Nothing here is tested on the host; everything it calls is. */
#include "app/device.h"
#include "drivers/rn41.h"
#include "drivers/sd_spi.h"
#include "hal/stm32f4/hal.h"
#include "hal/stm32f4/regs.h"
#if FW_SIMULATED
#include "hal/host/flash_model.h"
#endif

#define RN41_BAUD 115200u

static size_t link_write(void *ctx, const uint8_t *data, size_t n) { return usart1_write(data, n); }
/* STATUS flags from the board: why it reset, the supply, the clock. */
static uint16_t board_status(void *ctx) {
    const unsigned cause = reset_cause();
    return (uint16_t)((cause & RESET_WATCHDOG ? STATUS_WATCHDOG_RESET : 0) |
                      (cause & RESET_BROWNOUT ? STATUS_BROWNOUT_RESET : 0) | (power_low() ? STATUS_LOW_SUPPLY : 0) |
                      (clock_fault() ? STATUS_CLOCK_FAULT : 0));
}
static uint16_t battery(void *ctx) { return battery_mv(); }
static uint8_t power(void *ctx) { return charger_flags(); }
static void reboot(void *ctx) {
    /* Let the ACK leave the UART first, to its last stop bit: the data and shift registers hold
     * two bytes after the ring is empty (bounded: 4 KiB at 115200 baud < 0.4 s). */
    uint64_t deadline = time_us() + 500000u;
    while (!usart1_tx_done() && before(deadline)) usart1_service();
    system_reset();
}

/* The self-test's waits: sleep between interrupts, the link's transmitter kept going. */
static void self_test_wait_us(void *ctx, uint32_t us) {
    const uint64_t end = time_us() + us;
    while (before(end)) {
        usart1_service();
        cpu_wfi();
    }
}

static device_t device;
#if FW_SIMULATED
/* The main loop stopped for `us` as by a flash erase, interrupts served. It sleeps between the
 * SysTicks: QEMU (-icount, sleep=off) then skips the idle time, so the 1 s erase costs
 * milliseconds of real time instead of seconds (more on a loaded machine). */
static void busy_wait_us(uint32_t us) {
    uint64_t end = time_us() + us;
    while (before(end)) cpu_wfi();
}

static lsm9ds0_sim_t sim;
/* QEMU ignores internal flash programming, so the calibration store is the NOR flash model the
 * host tests use, kept in a RAM region outside every section of the image (linker symbol): QEMU
 * reloads only the image's sections on a reset, so a saved set survives `reboot` as on the
 * module — but not a restart of QEMU. */
extern flash_model_t _ram_flash;
_Static_assert(sizeof(flash_model_t) <= 8 * 1024 - 16, "the flash model must fit RAM_FLASH (ld/qemu_netduinoplus2.ld)");
#else
static sd_log_t sd_log;
static sd_spi_t sd_card;
#endif

#if !FW_SIMULATED
/* While the RN-41 is configured: each answer may take its whole timeout, several of them
 * together longer than the watchdog's 5.6 s (its shortest); every wait in the driver is bounded. */
static void rn41_service(void) {
    usart1_service();
    watchdog_refresh();
}
#endif

/* Start-up. Every step is bounded (each hardware wait has a timeout); the watchdog, started
 * first, is fed between the steps. */
void fw_init(void) {
    clock_init_168mhz(); /* without the crystal: the same 168 MHz from HSI */
    systick_init(clock_core_hz());
    board_vectors_to_ram(); /* before any interrupt: SysTick and USART1 run during flash erases */
    cpu_irq_enable();
    watchdog_start();
    const unsigned cause = reset_cause_take();
    power_init();
    power_ensure_bor_level3(); /* once per chip: brown-out reset at 2.7 V from the next reset on */
    usart1_init(clock_pclk2_hz(), RN41_BAUD);
    /* A delimiter first: whatever a reset cut off before is a closed, dropped frame. */
    usart1_write((const uint8_t[]){0}, 1);
    adc_init();
    uint8_t serial[12];
    board_serial(serial);
    static const device_io_t io = {link_write, battery, power, reboot, board_status, NULL, self_test_wait_us};
    (void)cause;
#if FW_SIMULATED
    /* The store's bytes are left as they are: after a reset they hold what was saved before
     * (at power-on QEMU's RAM reads 0, which the store's CRC check rejects: identity). */
    _ram_flash.steps = 0;
    _ram_flash.cut_after = -1;
    _ram_flash.erase_us = 1000000u; /* a sector erase as on the chip: the main loop stops for 1 s */
    _ram_flash.wait_us = busy_wait_us;
    static flash_dev_t flash;
    flash = flash_model_dev(&_ram_flash);
    lsm9ds0_sim_init(&sim, time_us);
    device_init(&device, &io, lsm9ds0_sim_g(&sim), lsm9ds0_sim_xm(&sim), &flash, NULL, &sim, serial, time_us());
#else
    /* Name the Bluetooth module after the chip's id, so modules are told apart when pairing —
     * after a power-on only: the RN-41 shares the supply, so it has just booted (inside its
     * configuration window, no host connected). After any other reset it kept running, maybe
     * connected, and "$$$" would reach the host as data. */
    bool rn41_configured = false;
    rn41_status_t rn41_status = RN41_OK;
    uint16_t rn41_version_x100 = 0;
    if (cause & RESET_POWER_ON) {
        char name[10];
        rn41_name_from_uid(serial, name);
        static const rn41_uart_t rn41 = {usart1_write, usart1_read, rn41_service, time_us};
        /* on failure the module keeps its old name: not fatal */
        rn41_status = rn41_configure(&rn41, name, &rn41_version_x100);
        rn41_configured = true;
        watchdog_refresh();
    }
    static flash_dev_t flash;
    flash = internal_flash_dev();
    spi_init();
    static const sd_spi_bus_t sd_bus = {spi2_xfer, spi2_select, spi2_set_fast, time_us};
    static block_dev_t sd;
    sd_log_init(&sd_log, sd_spi_init(&sd_card, &sd_bus, &sd) == 0 ? &sd : NULL);
    watchdog_refresh();
    device_init(&device, &io, spi_lsm9ds0_g(), spi_lsm9ds0_xm(), &flash, &sd_log, NULL, serial, time_us());
    if (rn41_configured) device_set_rn41(&device, (int8_t)rn41_status, rn41_version_x100); /* for the self-test */
#endif
    watchdog_refresh();
}

/* One pass of the main loop. */
void fw_step(void) {
    uint8_t rx[64];
    size_t n = usart1_read(rx, sizeof rx);
    if (n) device_rx(&device, rx, n, device_clock_us(&device, time_us()));
    const uint64_t now = device_clock_us(&device, time_us());
    device_poll(&device, now);
    /* The watchdog is fed only while samples are being taken: a loop that runs but no longer
     * samples resets the module too. */
    if (device_healthy(&device, now)) watchdog_refresh();
    usart1_service();
    /* Sleep until the next interrupt (SysTick every 1 ms, UART): the battery lasts. A byte
     * that arrived after the read above has set its interrupt pending and WFI returns. */
    if (n == 0 && (usart1_tx_pending() == 0 || !hal_is_qemu())) cpu_wfi();
}

#if FW_REGFILE
device_t *fw_device(void) { return &device; } /* host tests: the device state behind the loop */
#else
int main(void) {
    fw_init();
    for (;;) fw_step();
}
#endif
