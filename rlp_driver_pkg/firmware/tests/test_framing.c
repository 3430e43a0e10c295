/* CRC, COBS and the streaming receiver, beyond the shared vectors: round trips of every
 * length and resynchronization after damage. */
#include <string.h>

#include "check.h"
#include "rlp_cobs.h"
#include "rlp_crc.h"
#include "rlp_protocol.h"

static void test_crc_check_value(void)
{
    CHECK(rlp_crc16(RLP_CRC_INIT, (const uint8_t *)"123456789", 9) == 0x29B1);
    /* Incremental use gives the same result. */
    CHECK(rlp_crc16(rlp_crc16(RLP_CRC_INIT, (const uint8_t *)"1234", 4),
                    (const uint8_t *)"56789", 5) == 0x29B1);
}

static void test_cobs_round_trip_all_lengths(void)
{
    uint8_t in[600], enc[RLP_COBS_MAX(600)], dec[700];
    size_t len, i, n;
    for (len = 0; len <= sizeof in; len++) {
        for (i = 0; i < len; i++)
            in[i] = (uint8_t)((i * 37 + len) % 7 == 0 ? 0 : i * 13 + 1);
        n = rlp_cobs_encode(in, len, enc);
        CHECK(n <= RLP_COBS_MAX(len));
        CHECK(memchr(enc, 0, n) == NULL);
        CHECK(rlp_cobs_decode(enc, n, dec) == (long)len);
        CHECK(memcmp(in, dec, len) == 0);
    }
}

static void test_cobs_rejects_bad_input(void)
{
    uint8_t out[16];
    const uint8_t overrun[] = {0x05, 0x01, 0x02};
    const uint8_t zero_code[] = {0x02, 0x01, 0x00};
    CHECK(rlp_cobs_decode(overrun, sizeof overrun, out) == -1);
    CHECK(rlp_cobs_decode(zero_code, sizeof zero_code, out) == -1);
}

static size_t push_all(rlp_rx *rx, const uint8_t *bytes, size_t len, rlp_frame *last)
{
    size_t i, frames = 0;
    for (i = 0; i < len; i++)
        frames += (size_t)rlp_rx_push(rx, bytes[i], last);
    return frames;
}

static void test_rx_round_trip_and_resync(void)
{
    rlp_rx rx;
    rlp_frame f;
    rlp_joint_targets jt = {2, {0.5f, -0.25f}}, back;
    uint8_t payload[RLP_MAX_PAYLOAD], wire[RLP_MAX_WIRE], bad[RLP_MAX_WIRE];
    size_t n = rlp_frame_encode(RLP_JOINT_TARGETS, 42, payload,
                                rlp_pack_joint_targets(&jt, payload), wire);
    size_t i;

    rlp_rx_init(&rx);
    CHECK(push_all(&rx, wire, n, &f) == 1);
    CHECK(f.version == RLP_PROTOCOL_VERSION && f.type == RLP_JOINT_TARGETS && f.seq == 42);
    CHECK(rlp_unpack_joint_targets(f.payload, f.len, &back) == 0);
    CHECK(back.count == 2 && back.pos[0] == 0.5f && back.pos[1] == -0.25f);

    /* Every single flipped bit is caught (CRC or framing), and the next frame survives. */
    for (i = 0; i < (n - 1) * 8; i++) {
        memcpy(bad, wire, n);
        bad[i / 8] ^= (uint8_t)(1u << (i % 8));
        rlp_rx_init(&rx);
        /* A flip that makes a 0x00 splits the frame; either way no bad frame gets through. */
        push_all(&rx, bad, n, &f);
        CHECK(rx.crc_errors + rx.framing_errors >= 1);
        CHECK(push_all(&rx, wire, n, &f) == 1);
    }

    /* A run longer than any frame is one framing error; the receiver recovers. */
    rlp_rx_init(&rx);
    memset(bad, 0x55, sizeof bad);
    for (i = 0; i < 5; i++)
        push_all(&rx, bad, sizeof bad, &f);
    CHECK(rx.framing_errors == 1);
    CHECK(push_all(&rx, (const uint8_t *)"\0", 1, &f) == 0);
    CHECK(push_all(&rx, wire, n, &f) == 1);
}

static void test_encode_refuses_oversize(void)
{
    uint8_t payload[RLP_MAX_PAYLOAD + 1] = {0}, wire[RLP_MAX_WIRE];
    CHECK(rlp_frame_encode(RLP_TELEMETRY, 0, payload, RLP_MAX_PAYLOAD, wire) > 0);
    CHECK(rlp_frame_encode(RLP_TELEMETRY, 0, payload, RLP_MAX_PAYLOAD + 1, wire) == 0);
}

int main(void)
{
    test_crc_check_value();
    test_cobs_round_trip_all_lengths();
    test_cobs_rejects_bad_input();
    test_rx_round_trip_and_resync();
    test_encode_refuses_oversize();
    return CHECK_RESULT();
}
