/* Writes a real SD log with the firmware's own code: the whole device (app/device.c, simulated
 * sensor, sd_log.c, the FAT32 driver) on the host, logging onto a FAT32 disk image through the
 * file-backed block device, as the module does onto its card. The end-to-end test then checks the
 * image with fsck.fat, takes LOG00001.BIN out with mtools and drops it on the page.
 *
 *   sd-log-session IMAGE SECONDS [SESSION_ID]     (IMAGE: an existing mkfs.fat -F 32 image)
 *
 * With SESSION_ID (hex) the log is started by start_log_session, as the app's *Record on modules*
 * does, and its LOG_START carries the id; without, by a plain start_log (session 0).
 *
 * The sensor is still for 2 s (the gyroscope start-up measurement), then spins about z at 45 °/s.
 * Built and run by tests/e2e/firmware-logs.e2e.test.ts. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "app/device.h"
#include "hal/host/file_block_dev.h"
#include "hal/host/flash_model.h"
#include "protocol/encoder.h"

static uint64_t t_us;
static uint64_t now_us(void) { return t_us; }
static size_t link_write(void *ctx, const uint8_t *data, size_t n) {
    (void)ctx, (void)data;
    return n;
}
static uint16_t battery(void *ctx) {
    (void)ctx;
    return 3900;
}
static uint8_t power(void *ctx) {
    (void)ctx;
    return POWER_GOOD;
}
static void reboot(void *ctx) { (void)ctx; }
static const device_io_t io = {link_write, battery, power, reboot, NULL};
static const uint8_t serial[12] = {0x4d, 0x41, 0x52, 0x47, 0, 0, 0, 0, 0, 0, 0, 0x2a};

static device_t dev;
static lsm9ds0_sim_t sim;
static flash_model_t flash;
static sd_log_t log_;

static void run_for(uint64_t duration_us) {
    for (uint64_t end = t_us + duration_us; t_us < end; t_us += 500) device_poll(&dev, t_us);
}

static void command_with(msg_command_t c, uint8_t seq) {
    msg_t m = {.type = MSG_COMMAND, .u.command = c};
    uint8_t buf[FRAME_MAX_WIRE_LEN];
    size_t n = msg_encode(&m, seq, buf, sizeof buf);
    device_rx(&dev, buf, n, t_us);
}

static void command(uint8_t opcode, uint8_t seq) { command_with((msg_command_t){.opcode = opcode}, seq); }

int main(int argc, char **argv) {
    if (argc != 3 && argc != 4) {
        fprintf(stderr, "usage: %s IMAGE SECONDS [SESSION_ID]\n", argv[0]);
        return 2;
    }
    file_block_dev_t img;
    if (file_block_dev_open(&img, argv[1]) != 0) {
        fprintf(stderr, "cannot open %s\n", argv[1]);
        return 1;
    }
    block_dev_t bd = file_block_dev(&img);
    sd_log_init(&log_, &bd);
    flash_model_init(&flash);
    flash_dev_t flash_dev = flash_model_dev(&flash);
    lsm9ds0_sim_init(&sim, now_us);
    t_us = 1000;
    device_init(&dev, &io, lsm9ds0_sim_g(&sim), lsm9ds0_sim_xm(&sim), &flash_dev, &log_, &sim, serial, t_us);
    msg_command_t start = {.opcode = OP_START_LOG};
    if (argc == 4) {
        start.opcode = OP_START_LOG_SESSION;
        start.arg.session_id = (uint32_t)strtoul(argv[3], NULL, 16);
    }
    command_with(start, 1);
    run_for(2000000);
    sim.motion = (sim_motion_config_t){.profile = SIM_SPIN_Z, .rate_dps = 45.0f, .t0_us = t_us};
    run_for((uint64_t)(atof(argv[2]) * 1e6) - 2000000);
    command(OP_STOP_LOG, 2);
    run_for(10000);
    file_block_dev_close(&img);
    return 0;
}
