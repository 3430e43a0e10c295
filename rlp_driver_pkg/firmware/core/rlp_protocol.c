#include "rlp_protocol.h"

#include <string.h>

#include "rlp_cobs.h"
#include "rlp_crc.h"

/* Little-endian field access that works on any host byte order. */
static uint8_t *put_u16(uint8_t *p, uint16_t v)
{
    p[0] = (uint8_t)v;
    p[1] = (uint8_t)(v >> 8);
    return p + 2;
}

static uint8_t *put_u32(uint8_t *p, uint32_t v)
{
    p[0] = (uint8_t)v;
    p[1] = (uint8_t)(v >> 8);
    p[2] = (uint8_t)(v >> 16);
    p[3] = (uint8_t)(v >> 24);
    return p + 4;
}

static uint8_t *put_f32(uint8_t *p, float f)
{
    uint32_t v;
    memcpy(&v, &f, sizeof v);
    return put_u32(p, v);
}

static uint16_t get_u16(const uint8_t *p)
{
    return (uint16_t)((uint16_t)p[0] | (uint16_t)((uint16_t)p[1] << 8));  /* 16-bit int safe */
}

static uint32_t get_u32(const uint8_t *p)
{
    return (uint32_t)p[0] | ((uint32_t)p[1] << 8) | ((uint32_t)p[2] << 16) | ((uint32_t)p[3] << 24);
}

static float get_f32(const uint8_t *p)
{
    uint32_t v = get_u32(p);
    float f;
    memcpy(&f, &v, sizeof f);
    return f;
}

size_t rlp_pack_hello_reply(const rlp_hello_reply *m, uint8_t *out)
{
    uint8_t *p = out;
    unsigned i;
    *p++ = m->protocol_version;
    *p++ = m->firmware[0];
    *p++ = m->firmware[1];
    *p++ = m->firmware[2];
    *p++ = m->joint_count;
    p = put_u16(p, m->telemetry_period_ms);
    p = put_u16(p, m->watchdog_ms);
    for (i = 0; i < m->joint_count && i < RLP_MAX_JOINTS; i++) {
        p = put_f32(p, m->limits[i].min);
        p = put_f32(p, m->limits[i].max);
        p = put_f32(p, m->limits[i].max_speed);
    }
    return (size_t)(p - out);
}

int rlp_unpack_hello_reply(const uint8_t *p, size_t len, rlp_hello_reply *m)
{
    unsigned i;
    if (len < 9 || p[4] > RLP_MAX_JOINTS || len != 9u + 12u * p[4])
        return -1;
    m->protocol_version = p[0];
    m->firmware[0] = p[1];
    m->firmware[1] = p[2];
    m->firmware[2] = p[3];
    m->joint_count = p[4];
    m->telemetry_period_ms = get_u16(p + 5);
    m->watchdog_ms = get_u16(p + 7);
    for (i = 0; i < m->joint_count; i++) {
        m->limits[i].min = get_f32(p + 9 + 12 * i);
        m->limits[i].max = get_f32(p + 13 + 12 * i);
        m->limits[i].max_speed = get_f32(p + 17 + 12 * i);
    }
    return 0;
}

size_t rlp_pack_joint_targets(const rlp_joint_targets *m, uint8_t *out)
{
    uint8_t *p = out;
    unsigned i;
    *p++ = m->count;
    for (i = 0; i < m->count && i < RLP_MAX_JOINTS; i++)
        p = put_f32(p, m->pos[i]);
    return (size_t)(p - out);
}

int rlp_unpack_joint_targets(const uint8_t *p, size_t len, rlp_joint_targets *m)
{
    unsigned i;
    if (len < 1 || p[0] > RLP_MAX_JOINTS || len != 1u + 4u * p[0])
        return -1;
    m->count = p[0];
    for (i = 0; i < m->count; i++)
        m->pos[i] = get_f32(p + 1 + 4 * i);
    return 0;
}

size_t rlp_pack_laser(uint8_t on, uint8_t *out)
{
    out[0] = on ? 1 : 0;
    return 1;
}

int rlp_unpack_laser(const uint8_t *p, size_t len, uint8_t *on)
{
    if (len != 1)
        return -1;
    *on = p[0];
    return 0;
}

size_t rlp_pack_heartbeat_reply(const rlp_heartbeat_reply *m, uint8_t *out)
{
    out[0] = m->host_seq;
    put_u32(out + 1, m->time_ms);
    return 5;
}

int rlp_unpack_heartbeat_reply(const uint8_t *p, size_t len, rlp_heartbeat_reply *m)
{
    if (len != 5)
        return -1;
    m->host_seq = p[0];
    m->time_ms = get_u32(p + 1);
    return 0;
}

size_t rlp_pack_telemetry(const rlp_telemetry *m, uint8_t *out)
{
    uint8_t *p = out;
    unsigned i, n = m->count < RLP_MAX_JOINTS ? m->count : RLP_MAX_JOINTS;
    p = put_u32(p, m->time_ms);
    *p++ = (uint8_t)n;
    for (i = 0; i < n; i++)
        p = put_f32(p, m->pos[i]);
    for (i = 0; i < n; i++)
        p = put_f32(p, m->vel[i]);
    *p++ = m->laser;
    *p++ = m->ack_seq;
    p = put_u16(p, m->faults);
    p = put_u32(p, m->crc_errors);
    p = put_u32(p, m->framing_errors);
    p = put_u32(p, m->seq_gaps);
    p = put_u32(p, m->rejected);
    p = put_u32(p, m->watchdog_trips);
    return (size_t)(p - out);
}

int rlp_unpack_telemetry(const uint8_t *p, size_t len, rlp_telemetry *m)
{
    unsigned i, n;
    const uint8_t *q;
    if (len < 5 || p[4] > RLP_MAX_JOINTS || len != 5u + 8u * p[4] + 24u)
        return -1;
    m->time_ms = get_u32(p);
    n = m->count = p[4];
    for (i = 0; i < n; i++) {
        m->pos[i] = get_f32(p + 5 + 4 * i);
        m->vel[i] = get_f32(p + 5 + 4 * (n + i));
    }
    q = p + 5 + 8 * n;
    m->laser = q[0];
    m->ack_seq = q[1];
    m->faults = get_u16(q + 2);
    m->crc_errors = get_u32(q + 4);
    m->framing_errors = get_u32(q + 8);
    m->seq_gaps = get_u32(q + 12);
    m->rejected = get_u32(q + 16);
    m->watchdog_trips = get_u32(q + 20);
    return 0;
}

size_t rlp_pack_error(const rlp_error *m, uint8_t *out)
{
    out[0] = m->code;
    out[1] = m->about_type;
    out[2] = m->about_seq;
    out[3] = m->detail;
    return 4;
}

int rlp_unpack_error(const uint8_t *p, size_t len, rlp_error *m)
{
    if (len != 4)
        return -1;
    m->code = p[0];
    m->about_type = p[1];
    m->about_seq = p[2];
    m->detail = p[3];
    return 0;
}

size_t rlp_frame_encode(uint8_t type, uint8_t seq, const uint8_t *payload, size_t len,
                        uint8_t *out)
{
    uint8_t body[RLP_MAX_BODY];
    uint16_t crc;
    size_t n;

    if (len > RLP_MAX_PAYLOAD)
        return 0;
    body[0] = RLP_PROTOCOL_VERSION;
    body[1] = type;
    body[2] = seq;
    if (len)
        memcpy(body + RLP_HEADER, payload, len);
    crc = rlp_crc16(RLP_CRC_INIT, body, RLP_HEADER + len);
    put_u16(body + RLP_HEADER + len, crc);
    n = rlp_cobs_encode(body, RLP_HEADER + len + 2, out);
    out[n++] = 0;
    return n;
}

void rlp_rx_init(rlp_rx *rx)
{
    memset(rx, 0, sizeof *rx);
}

/* Checks the collected bytes once a delimiter arrives. */
static int rx_finish(rlp_rx *rx, rlp_frame *frame)
{
    long n = rlp_cobs_decode(rx->stuffed, rx->len, rx->body);
    uint16_t crc;

    if (n < (long)RLP_MIN_BODY || n > (long)RLP_MAX_BODY) {
        rx->framing_errors++;
        return 0;
    }
    crc = get_u16(rx->body + n - 2);
    if (rlp_crc16(RLP_CRC_INIT, rx->body, (size_t)n - 2) != crc) {
        rx->crc_errors++;
        return 0;
    }
    frame->version = rx->body[0];
    frame->type = rx->body[1];
    frame->seq = rx->body[2];
    frame->payload = rx->body + RLP_HEADER;
    frame->len = (size_t)n - RLP_MIN_BODY;
    return 1;
}

int rlp_rx_push(rlp_rx *rx, uint8_t byte, rlp_frame *frame)
{
    int got = 0;

    if (byte != 0) {
        if (rx->len < sizeof rx->stuffed) {
            rx->stuffed[rx->len++] = byte;
        } else if (!rx->overflow) {
            rx->overflow = 1;        /* one error per run, however long */
            rx->framing_errors++;
        }
        return 0;
    }
    if (!rx->overflow && rx->len > 0)
        got = rx_finish(rx, frame);
    rx->overflow = 0;
    rx->len = 0;
    return got;
}
