/* Checks the C core against the shared vectors in ../test_vectors.txt, the same file the
 * Python tests read. Usage: test_vectors PATH */
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "rlp_cobs.h"
#include "rlp_crc.h"
#include "rlp_protocol.h"

#define MAX_TOKENS 32

static int line_no;

static size_t parse_hex(const char *s, uint8_t *out, size_t cap)
{
    size_t n = 0;
    if (!strcmp(s, "-"))
        return 0;
    while (s[0] && s[1] && n < cap) {
        char pair[3] = {s[0], s[1], 0};
        out[n++] = (uint8_t)strtoul(pair, NULL, 16);
        s += 2;
    }
    return n;
}

static const char *field(char **tok, int n, const char *key)
{
    size_t k = strlen(key);
    int i;
    for (i = 0; i < n; i++)
        if (!strncmp(tok[i], key, k) && tok[i][k] == '=')
            return tok[i] + k + 1;
    fprintf(stderr, "line %d: no field %s\n", line_no, key);
    exit(2);
}

static unsigned long ufield(char **tok, int n, const char *key)
{
    return strtoul(field(tok, n, key), NULL, 0);
}

/* Reads a comma-separated list of numbers; returns how many. */
static unsigned flist(char **tok, int n, const char *key, float *out)
{
    const char *s = field(tok, n, key);
    unsigned count = 0;
    char *end;
    while (*s && count < RLP_MAX_JOINTS) {
        out[count++] = (float)strtod(s, &end);
        s = *end == ',' ? end + 1 : end;
    }
    return count;
}

static void check_crc(char **tok)
{
    uint8_t data[256];
    size_t n = parse_hex(tok[1], data, sizeof data);
    CHECK(rlp_crc16(RLP_CRC_INIT, data, n) == strtoul(tok[2], NULL, 16));
}

static void check_cobs(char **tok)
{
    uint8_t raw[256], stuffed[300], out[300];
    size_t nr = parse_hex(tok[1], raw, sizeof raw), ns = parse_hex(tok[2], stuffed, sizeof stuffed);
    size_t n = rlp_cobs_encode(raw, nr, out);
    CHECK(n == ns && memcmp(out, stuffed, n) == 0);
    CHECK(rlp_cobs_decode(stuffed, ns, out) == (long)nr && memcmp(out, raw, nr) == 0);
}

/* Packs the message a frame line describes; returns its type. */
static uint8_t build_payload(const char *name, char **f, int nf, uint8_t *payload, size_t *len)
{
    if (!strcmp(name, "hello")) {
        *len = 0;
        return RLP_HELLO;
    }
    if (!strcmp(name, "heartbeat")) {
        *len = 0;
        return RLP_HEARTBEAT;
    }
    if (!strcmp(name, "hello_reply")) {
        rlp_hello_reply m;
        float mn[4], mx[4], sp[4], fw[4];
        unsigned i;
        memset(&m, 0, sizeof m);
        m.protocol_version = (uint8_t)ufield(f, nf, "version");
        flist(f, nf, "firmware", fw);
        for (i = 0; i < 3; i++)
            m.firmware[i] = (uint8_t)fw[i];
        m.telemetry_period_ms = (uint16_t)ufield(f, nf, "telemetry_period_ms");
        m.watchdog_ms = (uint16_t)ufield(f, nf, "watchdog_ms");
        m.joint_count = (uint8_t)flist(f, nf, "min", mn);
        flist(f, nf, "max", mx);
        flist(f, nf, "max_speed", sp);
        for (i = 0; i < m.joint_count; i++) {
            m.limits[i].min = mn[i];
            m.limits[i].max = mx[i];
            m.limits[i].max_speed = sp[i];
        }
        *len = rlp_pack_hello_reply(&m, payload);
        return RLP_HELLO_REPLY;
    }
    if (!strcmp(name, "joint_targets")) {
        rlp_joint_targets m;
        m.count = (uint8_t)flist(f, nf, "pos", m.pos);
        *len = rlp_pack_joint_targets(&m, payload);
        return RLP_JOINT_TARGETS;
    }
    if (!strcmp(name, "laser")) {
        *len = rlp_pack_laser((uint8_t)ufield(f, nf, "on"), payload);
        return RLP_LASER;
    }
    if (!strcmp(name, "heartbeat_reply")) {
        rlp_heartbeat_reply m;
        m.host_seq = (uint8_t)ufield(f, nf, "host_seq");
        m.time_ms = (uint32_t)ufield(f, nf, "time_ms");
        *len = rlp_pack_heartbeat_reply(&m, payload);
        return RLP_HEARTBEAT_REPLY;
    }
    if (!strcmp(name, "telemetry")) {
        rlp_telemetry m;
        memset(&m, 0, sizeof m);
        m.time_ms = (uint32_t)ufield(f, nf, "time_ms");
        m.count = (uint8_t)flist(f, nf, "pos", m.pos);
        flist(f, nf, "vel", m.vel);
        m.laser = (uint8_t)ufield(f, nf, "laser");
        m.ack_seq = (uint8_t)ufield(f, nf, "ack_seq");
        m.faults = (uint16_t)ufield(f, nf, "faults");
        m.crc_errors = (uint32_t)ufield(f, nf, "crc_errors");
        m.framing_errors = (uint32_t)ufield(f, nf, "framing_errors");
        m.seq_gaps = (uint32_t)ufield(f, nf, "seq_gaps");
        m.rejected = (uint32_t)ufield(f, nf, "rejected");
        m.watchdog_trips = (uint32_t)ufield(f, nf, "watchdog_trips");
        *len = rlp_pack_telemetry(&m, payload);
        return RLP_TELEMETRY;
    }
    if (!strcmp(name, "error")) {
        rlp_error m;
        m.code = (uint8_t)ufield(f, nf, "code");
        m.about_type = (uint8_t)ufield(f, nf, "about_type");
        m.about_seq = (uint8_t)ufield(f, nf, "about_seq");
        m.detail = (uint8_t)ufield(f, nf, "detail");
        *len = rlp_pack_error(&m, payload);
        return RLP_ERROR;
    }
    fprintf(stderr, "line %d: unknown message %s\n", line_no, name);
    exit(2);
}

/* Unpacks and repacks a received payload: both directions agree with the vector. */
static int repack(uint8_t type, const uint8_t *p, size_t len, uint8_t *out, size_t *out_len)
{
    rlp_hello_reply hr;
    rlp_joint_targets jt;
    rlp_heartbeat_reply hb;
    rlp_telemetry t;
    rlp_error e;
    uint8_t on;
    switch (type) {
    case RLP_HELLO:
    case RLP_HEARTBEAT: *out_len = 0; return len == 0 ? 0 : -1;
    case RLP_HELLO_REPLY:
        if (rlp_unpack_hello_reply(p, len, &hr)) return -1;
        *out_len = rlp_pack_hello_reply(&hr, out); return 0;
    case RLP_JOINT_TARGETS:
        if (rlp_unpack_joint_targets(p, len, &jt)) return -1;
        *out_len = rlp_pack_joint_targets(&jt, out); return 0;
    case RLP_LASER:
        if (rlp_unpack_laser(p, len, &on)) return -1;
        *out_len = rlp_pack_laser(on, out); return 0;
    case RLP_HEARTBEAT_REPLY:
        if (rlp_unpack_heartbeat_reply(p, len, &hb)) return -1;
        *out_len = rlp_pack_heartbeat_reply(&hb, out); return 0;
    case RLP_TELEMETRY:
        if (rlp_unpack_telemetry(p, len, &t)) return -1;
        *out_len = rlp_pack_telemetry(&t, out); return 0;
    case RLP_ERROR:
        if (rlp_unpack_error(p, len, &e)) return -1;
        *out_len = rlp_pack_error(&e, out); return 0;
    }
    return -1;
}

static void check_frame(char **tok, int n)
{
    uint8_t payload[RLP_MAX_PAYLOAD], wire[RLP_MAX_WIRE], expect[RLP_MAX_WIRE * 2];
    uint8_t again[RLP_MAX_PAYLOAD];
    size_t len, again_len, nw, ne, i;
    uint8_t seq = (uint8_t)strtoul(tok[2], NULL, 10);
    uint8_t type = build_payload(tok[1], tok + 3, n - 4, payload, &len);
    rlp_rx rx;
    rlp_frame f;
    int got = 0;

    nw = rlp_frame_encode(type, seq, payload, len, wire);
    ne = parse_hex(tok[n - 1], expect, sizeof expect);
    CHECK(nw == ne && memcmp(wire, expect, nw) == 0);
    if (nw != ne || memcmp(wire, expect, nw) != 0)
        fprintf(stderr, "  line %d (%s): encoding differs\n", line_no, tok[1]);

    rlp_rx_init(&rx);
    for (i = 0; i < ne; i++)
        got += rlp_rx_push(&rx, expect[i], &f);
    CHECK(got == 1);
    if (got != 1)
        return;
    CHECK(f.version == RLP_PROTOCOL_VERSION && f.type == type && f.seq == seq);
    CHECK(repack(type, f.payload, f.len, again, &again_len) == 0);
    CHECK(again_len == len && memcmp(again, payload, len) == 0);
}

static void check_stream(char **tok, int n)
{
    static uint8_t data[4096];
    size_t len = parse_hex(tok[1], data, sizeof data), i;
    rlp_rx rx;
    rlp_frame f;
    unsigned long frames = 0;
    rlp_rx_init(&rx);
    for (i = 0; i < len; i++)
        frames += (unsigned long)rlp_rx_push(&rx, data[i], &f);
    CHECK(frames == ufield(tok, n, "frames"));
    CHECK(rx.crc_errors == ufield(tok, n, "crc"));
    CHECK(rx.framing_errors == ufield(tok, n, "framing"));
    if (frames != ufield(tok, n, "frames") || rx.crc_errors != ufield(tok, n, "crc") ||
        rx.framing_errors != ufield(tok, n, "framing"))
        fprintf(stderr, "  line %d: stream got frames=%lu crc=%lu framing=%lu\n", line_no,
                frames, (unsigned long)rx.crc_errors, (unsigned long)rx.framing_errors);
}

int main(int argc, char **argv)
{
    static char line[8192];
    char *tok[MAX_TOKENS];
    int counts[4] = {0, 0, 0, 0};
    FILE *fp;

    if (argc != 2 || !(fp = fopen(argv[1], "r"))) {
        fprintf(stderr, "usage: test_vectors PATH/test_vectors.txt\n");
        return 2;
    }
    while (fgets(line, sizeof line, fp)) {
        int n = 0;
        char *s = strtok(line, " \t\r\n");
        line_no++;
        while (s && n < MAX_TOKENS && s[0] != '#') {
            tok[n++] = s;
            s = strtok(NULL, " \t\r\n");
        }
        if (n == 0)
            continue;
        if (!strcmp(tok[0], "crc") && n == 3) {
            check_crc(tok);
            counts[0]++;
        } else if (!strcmp(tok[0], "cobs") && n == 3) {
            check_cobs(tok);
            counts[1]++;
        } else if (!strcmp(tok[0], "frame") && n >= 4) {
            check_frame(tok, n);
            counts[2]++;
        } else if (!strcmp(tok[0], "stream") && n == 5) {
            check_stream(tok, n);
            counts[3]++;
        } else {
            fprintf(stderr, "line %d: cannot read this vector\n", line_no);
            return 2;
        }
    }
    fclose(fp);
    printf("vectors: %d crc, %d cobs, %d frame, %d stream\n", counts[0], counts[1], counts[2],
           counts[3]);
    CHECK(counts[0] > 0 && counts[1] > 0 && counts[2] > 0 && counts[3] > 0);
    return CHECK_RESULT();
}
