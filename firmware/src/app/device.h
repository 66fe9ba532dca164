/* The sensor module: sampling at a steady rate, calibration, on-board Madgwick, streaming,
 * SD logging and command handling. Hardware-independent: everything outside comes in through
 * device_io_t and the driver seams, so the same code runs on the STM32F405, in QEMU and in
 * host tests. */
#ifndef APP_DEVICE_H
#define APP_DEVICE_H

#include <stdbool.h>
#include <stdint.h>

#include "app/gyro_startup.h"
#include "app/madgwick.h"
#include "app/sd_log.h"
#include "drivers/flash_dev.h"
#include "drivers/lsm9ds0.h"
#include "protocol/decoder.h"
#include "sim/lsm9ds0_sim.h"

#define FW_VERSION_MAJOR 0
#define FW_VERSION_MINOR 2
#define FW_VERSION_PATCH 2
#define DEVICE_DEFAULT_RATE_HZ 100u
#define DEVICE_STATUS_PERIOD_US 1000000u
/* After the sensor is switched on, the gyroscope's low-pass filter (12.5 Hz, τ ≈ 13 ms) settles:
 * the start-up measurement takes samples from then on (15 τ). */
#define DEVICE_SENSOR_SETTLE_US 200000u
/* A sensor with no new conversion for this many samples in a row is initialised again (it may
 * have lost its configuration in a supply dip). */
#define DEVICE_STALE_REINIT 10u
/* device_healthy: samples are being taken (the watchdog is fed only then). */
#define DEVICE_HEALTHY_GAP_US 1000000u

typedef struct {
    /* Queue bytes for the link (RN-41 UART); returns the number accepted (all or none). */
    size_t (*link_write)(void *ctx, const uint8_t *data, size_t n);
    uint16_t (*battery_mv)(void *ctx);
    uint8_t (*power_flags)(void *ctx); /* POWER_CHARGING | POWER_GOOD */
    void (*reboot)(void *ctx);         /* after the ACK has been sent */
    /* STATUS_WATCHDOG_RESET | STATUS_BROWNOUT_RESET | STATUS_LOW_SUPPLY | STATUS_CLOCK_FAULT, may be
     * NULL. While STATUS_LOW_SUPPLY is set, nothing is written to flash or the SD card. */
    uint16_t (*board_status)(void *ctx);
    void *ctx;
    /* Sleep (interrupts served, the link kept going) for the self-test's waits; NULL: the chip's
     * self-test is not run (reported not checked). */
    void (*wait_us)(void *ctx, uint32_t us);
} device_io_t;

typedef struct {
    device_io_t io;
    lsm9ds0_t imu;
    bool imu_ok;
    const flash_dev_t *flash; /* calibration store, NULL = none */
    sd_log_t *log;            /* NULL = no SD card slot in this build */
    lsm9ds0_sim_t *sim;       /* NULL in the hardware build: test-only commands are NACKed */
    uint8_t serial[12];
    /* The RN-41's configuration at this power-on (rn41_status_t), for the self-test; only the
     * hardware image configures it, after a power-on only (device_set_rn41). */
    bool rn41_configured;
    int8_t rn41_status;
    uint16_t rn41_version_x100; /* its firmware version ×100, 0 unknown */

    uint8_t rate_hz, node_id;
    bool streaming;
    calibration_t cal; /* the set in force */
    bool cal_converts; /* it converts the accelerometer or magnetometer (not both identity) */
    bool cal_unsaved;  /* it came from a CAL_SET not saved since */
    bool gyr_offset_stored, sensor_fault;
    gyro_startup_t gyro;
    madgwick_t ahrs;
    lsm9ds0_raw_t last_raw;

    uint64_t next_sample_us, next_status_us;
    uint64_t sensor_on_us;   /* when the sensor was (last) switched on */
    uint64_t last_sample_us; /* device_healthy */
    bool sample_waited;      /* the due sample waits for the sensor's data-ready */
    uint16_t stale_run;      /* samples in a row with a sensor that had no new conversion */
    uint32_t sensor_restarts;
    uint8_t tx_seq;
    uint32_t samples_dropped;
    decoder_t rx;
    /* The time base (device_clock_us): the timer, or in the simulated build the timer running
     * clock_ppb parts per billion fast from (anchor_timer_us, anchor_clock_us) on. */
    int32_t clock_ppb;
    uint64_t anchor_timer_us, anchor_clock_us, last_timer_us;
} device_t;

/* Bring the device up: sensor (WHO_AM_I, ranges), calibration from flash or the identity. */
void device_init(device_t *d, const device_io_t *io, spi_dev_t imu_g, spi_dev_t imu_xm, const flash_dev_t *flash,
                 sd_log_t *log, lsm9ds0_sim_t *sim, const uint8_t serial[12], uint64_t now_us);
/* The result of rn41_configure at this power-on and the version it read (the self-test reports them). */
void device_set_rn41(device_t *d, int8_t rn41_status, uint16_t rn41_version_x100);
/* The device's time base at this timer reading (µs since boot): every t_us the device sends or
 * logs, and the now_us given to device_rx and device_poll. The timer itself, except after the
 * test-only sim_set_clock_ppm (a crystal that runs fast or slow, for the time-sync tests). */
uint64_t device_clock_us(device_t *d, uint64_t timer_us);
/* Feed received link bytes (commands). */
void device_rx(device_t *d, const uint8_t *data, size_t n, uint64_t now_us);
/* Call often (at least every millisecond): takes a sample when one is due, sends status, syncs
 * the log. Samples follow the sensor's data-ready: a due sample waits up to a quarter period
 * for new data on all three sensors, and the grid then restarts from it, so at 100 Hz the
 * samples lock to the magnetometer's conversions instead of beating against them. */
void device_poll(device_t *d, uint64_t now_us);
/* True while samples are being taken (none missing for DEVICE_HEALTHY_GAP_US): the main loop
 * feeds the watchdog only then. */
bool device_healthy(const device_t *d, uint64_t now_us);

#endif
