#include "rlp_board.h"

#include <math.h>
#include <string.h>

void rlp_board_default_config(rlp_board_config *cfg)
{
    memset(cfg, 0, sizeof *cfg);
    cfg->joint_count = 2;
    /* pan +-90 deg, tilt -60..+45 deg; setpoints move at most 3 rad/s. */
    cfg->limits[0].min = -1.5707964f;
    cfg->limits[0].max = 1.5707964f;
    cfg->limits[0].max_speed = 3.0f;
    cfg->limits[1].min = -1.0471976f;
    cfg->limits[1].max = 0.7853982f;
    cfg->limits[1].max_speed = 3.0f;
    /* 200 ms trips the watchdog 50 ms inside the 250 ms safety rule (docs/safety.md). */
    cfg->watchdog_ms = 200;
    cfg->telemetry_period_ms = 20;
}

static void send_message(rlp_board *b, uint8_t type, const uint8_t *payload, size_t len)
{
    uint8_t wire[RLP_MAX_WIRE];
    size_t n = rlp_frame_encode(type, b->tx_seq++, payload, len, wire);
    if (n)
        b->io.send(b->io.ctx, wire, n);
}

static void send_error(rlp_board *b, uint8_t code, const rlp_frame *f, uint8_t detail)
{
    uint8_t payload[4];
    rlp_error e;
    e.code = code;
    e.about_type = f->type;
    e.about_seq = f->seq;
    e.detail = detail;
    b->rejected++;
    b->faults |= RLP_FAULT_REJECTED;
    send_message(b, RLP_ERROR, payload, rlp_pack_error(&e, payload));
}

static void send_telemetry(rlp_board *b)
{
    uint8_t payload[RLP_MAX_PAYLOAD];
    rlp_telemetry t;
    rlp_board_telemetry(b, &t);
    send_message(b, RLP_TELEMETRY, payload, rlp_pack_telemetry(&t, payload));
}

static void set_laser(rlp_board *b, int on)
{
    b->laser_on = on;
    b->io.laser_write(b->io.ctx, on);
}

static void read_joint(const rlp_board *b, uint8_t j, float *pos, float *vel)
{
    if (!b->io.read_joint || !b->io.read_joint(b->io.ctx, j, pos, vel)) {
        *pos = b->setpoint[j];
        *vel = b->setpoint_vel[j];
    }
}

/* Holds every joint where it is now. */
static void hold(rlp_board *b)
{
    uint8_t j;
    float pos, vel;
    for (j = 0; j < b->cfg.joint_count; j++) {
        read_joint(b, j, &pos, &vel);
        b->target[j] = b->setpoint[j] = pos;
        b->setpoint_vel[j] = 0.0f;
        b->io.servo_write(b->io.ctx, j, pos);
    }
}

void rlp_board_init(rlp_board *b, const rlp_board_config *cfg, const rlp_board_io *io,
                    uint32_t now_ms)
{
    uint8_t j;
    memset(b, 0, sizeof *b);
    b->cfg = *cfg;
    if (b->cfg.joint_count > RLP_MAX_JOINTS)
        b->cfg.joint_count = RLP_MAX_JOINTS;
    b->io = *io;
    rlp_rx_init(&b->rx);
    b->now_ms = b->last_tick_ms = b->last_command_ms = now_ms;
    b->next_telemetry_ms = now_ms + cfg->telemetry_period_ms;
    for (j = 0; j < b->cfg.joint_count; j++) {
        b->target[j] = b->setpoint[j] = cfg->initial[j];
        io->servo_write(io->ctx, j, cfg->initial[j]);
    }
    /* Boot safe: laser off, and the watchdog counts as tripped until a first command. */
    set_laser(b, 0);
    b->watchdog_tripped = 1;
    b->faults = RLP_FAULT_WATCHDOG;
}

/* A frame the board acts on. Only valid joint targets feed the watchdog (feed = 1). */
static void accept_command(rlp_board *b, const rlp_frame *f, int feed)
{
    if (feed) {
        b->last_command_ms = b->now_ms;
        b->watchdog_tripped = 0;
        b->armed = 1;
        b->faults &= (uint16_t)~RLP_FAULT_WATCHDOG;
    }
    b->faults &= (uint16_t)~RLP_FAULT_REJECTED;
    b->ack_seq = f->seq;
}

/* A bad command is a reason to stop: the beam goes off at once, and LASER on is refused
 * until a valid JOINT_TARGETS follows (the watchdog alone would allow it for up to 200 ms). */
static void disarm(rlp_board *b)
{
    set_laser(b, 0);
    b->armed = 0;
}

static void reject_joint_targets(rlp_board *b, const rlp_frame *f, uint8_t code, uint8_t detail)
{
    disarm(b);
    send_error(b, code, f, detail);
}

static void on_joint_targets(rlp_board *b, const rlp_frame *f)
{
    rlp_joint_targets m;
    uint8_t j;
    int clamped = 0;

    if (rlp_unpack_joint_targets(f->payload, f->len, &m) != 0 || m.count != b->cfg.joint_count) {
        reject_joint_targets(b, f, RLP_ERR_BAD_LENGTH, (uint8_t)(1 + 4 * b->cfg.joint_count));
        return;
    }
    /* Reject the whole frame if any value is not a number: nothing moves. */
    for (j = 0; j < m.count; j++) {
        if (!isfinite(m.pos[j])) {
            reject_joint_targets(b, f, RLP_ERR_BAD_VALUE, j);
            return;
        }
    }
    for (j = 0; j < m.count; j++) {
        float v = m.pos[j];
        const rlp_joint_limit *lim = &b->cfg.limits[j];
        if (v < lim->min || v > lim->max) {
            v = v < lim->min ? lim->min : lim->max;
            clamped = 1;
        }
        b->target[j] = v;
    }
    if (clamped)
        b->faults |= RLP_FAULT_CLAMPED;
    else
        b->faults &= (uint16_t)~RLP_FAULT_CLAMPED;
    accept_command(b, f, 1);
}

static void on_laser(rlp_board *b, const rlp_frame *f)
{
    uint8_t on;
    if (rlp_unpack_laser(f->payload, f->len, &on) != 0) {
        send_error(b, RLP_ERR_BAD_LENGTH, f, 1);
        return;
    }
    if (on > 1) {
        disarm(b);
        send_error(b, RLP_ERR_BAD_VALUE, f, 0xFF);
        return;
    }
    /* LASER never feeds the watchdog: on is honoured only while joint targets are fresh. */
    if (on && (b->watchdog_tripped || !b->armed)) {
        send_error(b, RLP_ERR_NOT_ARMED, f, 0);
        return;
    }
    accept_command(b, f, 0);
    set_laser(b, on);
}

static void on_hello(rlp_board *b, const rlp_frame *f)
{
    uint8_t payload[RLP_MAX_PAYLOAD];
    rlp_hello_reply r;
    if (f->len != 0) {
        send_error(b, RLP_ERR_BAD_LENGTH, f, 0);
        return;
    }
    r.protocol_version = RLP_PROTOCOL_VERSION;
    r.firmware[0] = RLP_FIRMWARE_MAJOR;
    r.firmware[1] = RLP_FIRMWARE_MINOR;
    r.firmware[2] = RLP_FIRMWARE_PATCH;
    r.joint_count = b->cfg.joint_count;
    r.telemetry_period_ms = b->cfg.telemetry_period_ms;
    r.watchdog_ms = b->cfg.watchdog_ms;
    memcpy(r.limits, b->cfg.limits, sizeof r.limits);
    b->ack_seq = f->seq;
    send_message(b, RLP_HELLO_REPLY, payload, rlp_pack_hello_reply(&r, payload));
}

static void on_heartbeat(rlp_board *b, const rlp_frame *f)
{
    uint8_t payload[8];
    rlp_heartbeat_reply r;
    if (f->len != 0) {
        send_error(b, RLP_ERR_BAD_LENGTH, f, 0);
        return;
    }
    r.host_seq = f->seq;
    r.time_ms = b->now_ms;
    b->ack_seq = f->seq;
    send_message(b, RLP_HEARTBEAT_REPLY, payload, rlp_pack_heartbeat_reply(&r, payload));
}

static void on_frame(rlp_board *b, const rlp_frame *f)
{
    if (f->version != RLP_PROTOCOL_VERSION) {
        send_error(b, RLP_ERR_BAD_VERSION, f, RLP_PROTOCOL_VERSION);
        return;
    }
    if (b->have_host_seq && f->type != RLP_HELLO)
        b->seq_gaps += (uint8_t)(f->seq - b->last_host_seq - 1u);
    b->have_host_seq = 1;
    b->last_host_seq = f->seq;

    switch (f->type) {
    case RLP_HELLO: on_hello(b, f); break;
    case RLP_JOINT_TARGETS: on_joint_targets(b, f); break;
    case RLP_LASER: on_laser(b, f); break;
    case RLP_HEARTBEAT: on_heartbeat(b, f); break;
    default: send_error(b, RLP_ERR_UNKNOWN_TYPE, f, 0); break;
    }
}

void rlp_board_receive(rlp_board *b, const uint8_t *bytes, size_t len, uint32_t now_ms)
{
    size_t i;
    rlp_frame f;
    b->now_ms = now_ms;
    for (i = 0; i < len; i++)
        if (rlp_rx_push(&b->rx, bytes[i], &f))
            on_frame(b, &f);
}

void rlp_board_tick(rlp_board *b, uint32_t now_ms)
{
    float dt = (float)(uint32_t)(now_ms - b->last_tick_ms) * 0.001f;
    int limited = 0;
    uint8_t j;

    b->now_ms = now_ms;
    b->last_tick_ms = now_ms;

    /* Watchdog first, so a stale target is never moved toward. */
    if (!b->watchdog_tripped && (uint32_t)(now_ms - b->last_command_ms) >= b->cfg.watchdog_ms) {
        b->watchdog_tripped = 1;
        b->watchdog_trips++;
        b->faults |= RLP_FAULT_WATCHDOG;
        disarm(b);
        hold(b);
        send_telemetry(b);
    }

    /* Rate limit: the setpoint walks toward the target at no more than max_speed. */
    for (j = 0; j < b->cfg.joint_count && dt > 0.0f; j++) {
        float step = b->target[j] - b->setpoint[j];
        float max_step = b->cfg.limits[j].max_speed * dt;
        if (step > max_step) {
            step = max_step;
            limited = 1;
        } else if (step < -max_step) {
            step = -max_step;
            limited = 1;
        }
        b->setpoint[j] += step;
        b->setpoint_vel[j] = step / dt;
        b->io.servo_write(b->io.ctx, j, b->setpoint[j]);
    }
    if (dt > 0.0f) {
        if (limited)
            b->faults |= RLP_FAULT_RATE_LIMITED;
        else
            b->faults &= (uint16_t)~RLP_FAULT_RATE_LIMITED;
    }

    if ((int32_t)(now_ms - b->next_telemetry_ms) >= 0) {
        send_telemetry(b);
        b->next_telemetry_ms += b->cfg.telemetry_period_ms;
        if ((int32_t)(now_ms - b->next_telemetry_ms) >= 0)   /* fell behind: skip, don't burst */
            b->next_telemetry_ms = now_ms + b->cfg.telemetry_period_ms;
    }
}

void rlp_board_telemetry(const rlp_board *b, rlp_telemetry *t)
{
    uint8_t j;
    memset(t, 0, sizeof *t);
    t->time_ms = b->now_ms;
    t->count = b->cfg.joint_count;
    for (j = 0; j < b->cfg.joint_count; j++)
        read_joint(b, j, &t->pos[j], &t->vel[j]);
    t->laser = (uint8_t)(b->laser_on ? 1 : 0);
    t->ack_seq = b->ack_seq;
    t->faults = b->faults;
    t->crc_errors = b->rx.crc_errors;
    t->framing_errors = b->rx.framing_errors;
    t->seq_gaps = b->seq_gaps;
    t->rejected = b->rejected;
    t->watchdog_trips = b->watchdog_trips;
}
