/* The board's behaviour, independent of the hardware: commands in, servo setpoints,
 * laser and telemetry out, and the watchdog (PROTOCOL.md section 3).
 *
 * The caller owns the clock and the I/O: feed received bytes with rlp_board_receive(),
 * call rlp_board_tick() often (every millisecond or so), and provide the callbacks. */
#ifndef RLP_BOARD_H
#define RLP_BOARD_H

#include <stddef.h>
#include <stdint.h>

#include "rlp_protocol.h"

#ifdef __cplusplus
extern "C" {
#endif

#define RLP_FIRMWARE_MAJOR 1
#define RLP_FIRMWARE_MINOR 1
#define RLP_FIRMWARE_PATCH 1

typedef struct {
    void *ctx;
    /* Drive joint `joint` toward `position` (rad). */
    void (*servo_write)(void *ctx, uint8_t joint, float position);
    /* Switch the laser output; on = 0 must always be honoured. */
    void (*laser_write)(void *ctx, int on);
    /* Measured position and velocity; NULL for open-loop servos (the setpoint is reported). */
    int (*read_joint)(void *ctx, uint8_t joint, float *position, float *velocity);
    /* Queue bytes for the UART. */
    void (*send)(void *ctx, const uint8_t *bytes, size_t len);
} rlp_board_io;

typedef struct {
    uint8_t joint_count;
    rlp_joint_limit limits[RLP_MAX_JOINTS];
    float initial[RLP_MAX_JOINTS];         /* where the joints rest at boot */
    uint16_t watchdog_ms;
    uint16_t telemetry_period_ms;
} rlp_board_config;

/* The RLP's two joints (docs/design.md section 4) with the defaults above. */
void rlp_board_default_config(rlp_board_config *cfg);

typedef struct {
    rlp_board_config cfg;
    rlp_board_io io;
    rlp_rx rx;

    float target[RLP_MAX_JOINTS];
    float setpoint[RLP_MAX_JOINTS];
    float setpoint_vel[RLP_MAX_JOINTS];
    int laser_on;
    int watchdog_tripped;
    int armed;              /* a valid JOINT_TARGETS since boot, the last trip and the last bad command */
    uint16_t faults;

    uint32_t now_ms, last_command_ms, last_tick_ms, next_telemetry_ms;
    uint8_t tx_seq, ack_seq, last_host_seq;
    int have_host_seq;

    uint32_t seq_gaps, rejected, watchdog_trips;
} rlp_board;

void rlp_board_init(rlp_board *b, const rlp_board_config *cfg, const rlp_board_io *io,
                    uint32_t now_ms);
void rlp_board_receive(rlp_board *b, const uint8_t *bytes, size_t len, uint32_t now_ms);
void rlp_board_tick(rlp_board *b, uint32_t now_ms);

/* The telemetry the board would send now. */
void rlp_board_telemetry(const rlp_board *b, rlp_telemetry *t);

#ifdef __cplusplus
}
#endif
#endif
