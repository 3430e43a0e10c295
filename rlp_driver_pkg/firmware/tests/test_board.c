/* The board logic with fake I/O and a fake clock: limits, rate limits, the watchdog and
 * the laser's fail-safe rules (PROTOCOL.md section 3). */
#include <math.h>
#include <string.h>

#include "check.h"
#include "rlp_board.h"

typedef struct {
    float servo[RLP_MAX_JOINTS];
    int laser;
    rlp_rx rx;                      /* decodes what the board sends */
    rlp_telemetry telemetry;
    int telemetry_count;
    rlp_error error;
    int error_count;
    rlp_hello_reply hello;
    int hello_count;
    rlp_heartbeat_reply heartbeat;
    int heartbeat_count;
} fake;

static void f_servo(void *ctx, uint8_t j, float pos) { ((fake *)ctx)->servo[j] = pos; }
static void f_laser(void *ctx, int on) { ((fake *)ctx)->laser = on; }

static void f_send(void *ctx, const uint8_t *bytes, size_t len)
{
    fake *f = ctx;
    rlp_frame fr;
    size_t i;
    for (i = 0; i < len; i++) {
        if (!rlp_rx_push(&f->rx, bytes[i], &fr))
            continue;
        if (fr.type == RLP_TELEMETRY && rlp_unpack_telemetry(fr.payload, fr.len, &f->telemetry) == 0)
            f->telemetry_count++;
        if (fr.type == RLP_ERROR && rlp_unpack_error(fr.payload, fr.len, &f->error) == 0)
            f->error_count++;
        if (fr.type == RLP_HELLO_REPLY && rlp_unpack_hello_reply(fr.payload, fr.len, &f->hello) == 0)
            f->hello_count++;
        if (fr.type == RLP_HEARTBEAT_REPLY &&
            rlp_unpack_heartbeat_reply(fr.payload, fr.len, &f->heartbeat) == 0)
            f->heartbeat_count++;
    }
}

static fake io_state;
static rlp_board board;
static uint32_t now;
static uint8_t host_seq;

static void setup(void)
{
    rlp_board_config cfg;
    rlp_board_io io = {&io_state, f_servo, f_laser, NULL, f_send};
    memset(&io_state, 0, sizeof io_state);
    rlp_rx_init(&io_state.rx);
    rlp_board_default_config(&cfg);
    now = 1000;
    host_seq = 0;
    rlp_board_init(&board, &cfg, &io, now);
}

static void send_raw(uint8_t type, const uint8_t *payload, size_t len)
{
    uint8_t wire[RLP_MAX_WIRE];
    size_t n = rlp_frame_encode(type, host_seq++, payload, len, wire);
    rlp_board_receive(&board, wire, n, now);
}

static void send_targets(float pan, float tilt)
{
    rlp_joint_targets jt = {2, {pan, tilt}};
    uint8_t p[RLP_MAX_PAYLOAD];
    send_raw(RLP_JOINT_TARGETS, p, rlp_pack_joint_targets(&jt, p));
}

static void send_laser(int on)
{
    uint8_t p[1];
    send_raw(RLP_LASER, p, rlp_pack_laser((uint8_t)on, p));
}

static void run_ms(uint32_t ms)
{
    uint32_t i;
    for (i = 0; i < ms; i++)
        rlp_board_tick(&board, ++now);
}

static void test_boot_is_safe(void)
{
    setup();
    run_ms(100);
    CHECK(io_state.laser == 0);
    CHECK(io_state.telemetry_count == 5);              /* 50 Hz */
    CHECK(io_state.telemetry.faults & RLP_FAULT_WATCHDOG);
    CHECK(io_state.telemetry.watchdog_trips == 0);     /* boot is not a trip */
}

static void test_handshake(void)
{
    setup();
    send_raw(RLP_HELLO, NULL, 0);
    CHECK(io_state.hello_count == 1);
    CHECK(io_state.hello.protocol_version == RLP_PROTOCOL_VERSION);
    CHECK(io_state.hello.joint_count == 2 && io_state.hello.watchdog_ms == 200);
    CHECK(io_state.hello.limits[1].max == 0.7853982f);
    CHECK(io_state.laser == 0);                        /* HELLO lights nothing */
    send_raw(RLP_HEARTBEAT, NULL, 0);
    CHECK(io_state.heartbeat_count == 1 && io_state.heartbeat.host_seq == 1);
}

static void test_targets_rate_limited_and_clamped(void)
{
    setup();
    send_targets(1.0f, 0.0f);
    run_ms(100);                                       /* 3 rad/s: 0.3 rad in 100 ms */
    CHECK(fabsf(io_state.servo[0] - 0.3f) < 1e-3f);
    CHECK(io_state.telemetry.faults & RLP_FAULT_RATE_LIMITED);
    CHECK(!(io_state.telemetry.faults & RLP_FAULT_WATCHDOG));
    send_targets(5.0f, -5.0f);                         /* outside both limits */
    run_ms(200);
    send_targets(5.0f, -5.0f);
    run_ms(200);
    send_targets(5.0f, -5.0f);
    run_ms(200);
    CHECK(fabsf(io_state.servo[0] - 1.5707964f) < 1e-6f);
    CHECK(fabsf(io_state.servo[1] + 1.0471976f) < 1e-6f);
    CHECK(io_state.telemetry.faults & RLP_FAULT_CLAMPED);
    CHECK(!(io_state.telemetry.faults & RLP_FAULT_RATE_LIMITED));
    CHECK(io_state.error_count == 0);
}

static void test_non_finite_rejected(void)
{
    setup();
    send_targets(0.2f, 0.0f);
    run_ms(100);
    send_targets(NAN, 0.0f);
    send_targets(0.0f, INFINITY);
    run_ms(100);
    CHECK(io_state.error_count == 2);
    CHECK(io_state.error.code == RLP_ERR_BAD_VALUE && io_state.error.detail == 1);
    CHECK(io_state.telemetry.rejected == 2);
    CHECK(io_state.telemetry.faults & RLP_FAULT_REJECTED);
    CHECK(fabsf(io_state.servo[0] - 0.2f) < 1e-6f);   /* nothing moved */
    CHECK(isfinite(io_state.servo[1]));
}

static void test_bad_frames_answered(void)
{
    uint8_t three[3] = {1, 2, 3}, two = 2;
    setup();
    send_raw(0x42, NULL, 0);
    CHECK(io_state.error.code == RLP_ERR_UNKNOWN_TYPE);
    send_raw(RLP_JOINT_TARGETS, three, 3);
    CHECK(io_state.error.code == RLP_ERR_BAD_LENGTH);
    send_raw(RLP_LASER, &two, 1);
    CHECK(io_state.error.code == RLP_ERR_BAD_VALUE && io_state.error.detail == 0xFF);
    CHECK(io_state.laser == 0);
    CHECK(io_state.error_count == 3);
}

/* The safety rule (docs/safety.md): the beam is off no later than 250 ms after the last
 * valid joint command; the board trips at 200 ms, a 50 ms margin for the line and the host. */
static void test_watchdog_turns_laser_off_and_holds(void)
{
    uint32_t t;
    setup();
    run_ms(5);                                         /* the trip falls between telemetry ticks */
    send_targets(1.0f, 0.5f);
    send_laser(1);
    CHECK(io_state.laser == 1);
    /* Commands every 50 ms keep it on. */
    for (t = 0; t < 10; t++) {
        run_ms(50);
        send_targets(1.0f, 0.5f);
    }
    CHECK(io_state.laser == 1);
    run_ms(199);
    CHECK(io_state.laser == 1);
    io_state.telemetry_count = 0;
    run_ms(1);                                         /* 200 ms after the last command */
    CHECK(io_state.laser == 0);
    CHECK(io_state.telemetry_count == 1);              /* reported at once */
    CHECK(io_state.telemetry.laser == 0 && (io_state.telemetry.faults & RLP_FAULT_WATCHDOG));
    CHECK(io_state.telemetry.watchdog_trips == 1);
    /* Held: the setpoint does not move on toward the old target. */
    t = (uint32_t)(io_state.servo[0] * 1e6f);
    run_ms(300);
    CHECK((uint32_t)(io_state.servo[0] * 1e6f) == t);
    CHECK(io_state.telemetry.watchdog_trips == 1);     /* one trip, not one per tick */

    /* Joint commands alone do not relight the laser; a fresh LASER on does. */
    send_targets(0.0f, 0.0f);
    run_ms(20);
    CHECK(io_state.laser == 0 && !(io_state.telemetry.faults & RLP_FAULT_WATCHDOG));
    send_laser(1);
    CHECK(io_state.laser == 1);
}

static void test_laser_alone_never_lights_the_beam(void)
{
    int i;
    setup();
    /* From boot: LASER on without any joint command is refused, every time. */
    for (i = 0; i < 20; i++) {
        send_laser(1);
        CHECK(io_state.laser == 0);
        run_ms(50);
    }
    CHECK(io_state.error.code == RLP_ERR_NOT_ARMED && io_state.error_count == 20);
    CHECK(io_state.telemetry.faults & RLP_FAULT_WATCHDOG);
    /* After a trip, LASER frames do not feed the watchdog either. */
    send_targets(0.1f, 0.1f);
    send_laser(1);
    CHECK(io_state.laser == 1);
    for (i = 0; i < 3; i++) {
        run_ms(50);
        send_laser(1);
    }
    CHECK(io_state.laser == 1);                        /* 150 ms since the targets */
    run_ms(50);
    CHECK(io_state.laser == 0);                        /* 200 ms: off, LASER frames or not */
    send_laser(1);
    CHECK(io_state.laser == 0 && io_state.error.code == RLP_ERR_NOT_ARMED);
    /* LASER off is always honoured. */
    send_targets(0.1f, 0.1f);
    send_laser(1);
    send_laser(0);
    CHECK(io_state.laser == 0);
}

static void test_bad_joint_targets_switch_the_laser_off(void)
{
    uint8_t three[3] = {1, 2, 3};
    setup();
    send_targets(0.1f, 0.1f);
    send_laser(1);
    CHECK(io_state.laser == 1);
    send_targets(NAN, 0.1f);                           /* a NaN: off at once, not 200 ms later */
    CHECK(io_state.laser == 0);
    send_targets(0.1f, 0.1f);
    send_laser(1);
    CHECK(io_state.laser == 1);
    send_raw(RLP_JOINT_TARGETS, three, 3);             /* malformed: off too */
    CHECK(io_state.laser == 0);
    /* Off until a valid target follows: LASER on right after a bad one is refused, though
     * the last valid target is still within the watchdog period. */
    run_ms(50);
    send_laser(1);
    CHECK(io_state.laser == 0 && io_state.error.code == RLP_ERR_NOT_ARMED);
    run_ms(100);
    CHECK(io_state.laser == 0);
    send_targets(0.1f, 0.1f);
    send_laser(1);
    CHECK(io_state.laser == 1);
    /* A LASER value other than 0 or 1 disarms it the same way. */
    send_raw(RLP_LASER, (const uint8_t *)"\x02", 1);
    CHECK(io_state.laser == 0);
    send_laser(1);
    CHECK(io_state.laser == 0 && io_state.error.code == RLP_ERR_NOT_ARMED);
    /* And NaN targets never feed the watchdog or arm it: the laser cannot be relit by them. */
    send_targets(NAN, NAN);
    send_laser(1);
    CHECK(io_state.laser == 0);
    run_ms(250);
    send_targets(NAN, NAN);
    send_laser(1);
    CHECK(io_state.laser == 0 && io_state.error.code == RLP_ERR_NOT_ARMED);
}

static void test_heartbeat_does_not_feed_watchdog(void)
{
    int i;
    setup();
    send_targets(0.0f, 0.0f);
    send_laser(1);
    for (i = 0; i < 10; i++) {
        run_ms(50);
        send_raw(RLP_HEARTBEAT, NULL, 0);
    }
    CHECK(io_state.laser == 0);
}

static void test_sequence_gaps_counted(void)
{
    setup();
    send_raw(RLP_HELLO, NULL, 0);
    send_targets(0, 0);
    host_seq += 3;                                     /* three frames lost */
    send_targets(0, 0);
    host_seq = 200;                                    /* a HELLO restarts the count */
    send_raw(RLP_HELLO, NULL, 0);
    send_targets(0, 0);
    run_ms(20);
    CHECK(io_state.telemetry.seq_gaps == 3);
    CHECK(io_state.telemetry.ack_seq == 201);
}

static void test_clock_wraps(void)
{
    setup();
    now = 0xFFFFFF00u;
    board.last_tick_ms = board.last_command_ms = board.next_telemetry_ms = now;
    send_targets(0.0f, 0.0f);
    send_laser(1);
    run_ms(199);                                       /* crosses 2^32 ms */
    CHECK(io_state.laser == 1);
    run_ms(1);
    CHECK(io_state.laser == 0);
}

int main(void)
{
    test_boot_is_safe();
    test_handshake();
    test_targets_rate_limited_and_clamped();
    test_non_finite_rejected();
    test_bad_frames_answered();
    test_watchdog_turns_laser_off_and_holds();
    test_laser_alone_never_lights_the_beam();
    test_bad_joint_targets_switch_the_laser_off();
    test_heartbeat_does_not_feed_watchdog();
    test_sequence_gaps_counted();
    test_clock_wraps();
    return CHECK_RESULT();
}
