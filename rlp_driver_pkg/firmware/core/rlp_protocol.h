/* RLP serial protocol v1: frames and messages (see ../../PROTOCOL.md). */
#ifndef RLP_PROTOCOL_H
#define RLP_PROTOCOL_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define RLP_PROTOCOL_VERSION 1u
#define RLP_MAX_JOINTS 4u
#define RLP_HEADER 3u                          /* version, type, seq */
#define RLP_MIN_BODY (RLP_HEADER + 2u)         /* + CRC */
#define RLP_MAX_BODY 64u
#define RLP_MAX_PAYLOAD (RLP_MAX_BODY - RLP_MIN_BODY)
#define RLP_MAX_STUFFED (RLP_MAX_BODY + 1u)
#define RLP_MAX_WIRE (RLP_MAX_STUFFED + 1u)    /* + delimiter */

enum rlp_type {
    RLP_HELLO = 0x01,
    RLP_JOINT_TARGETS = 0x02,
    RLP_LASER = 0x03,
    RLP_HEARTBEAT = 0x04,
    RLP_HELLO_REPLY = 0x81,
    RLP_HEARTBEAT_REPLY = 0x84,
    RLP_TELEMETRY = 0x85,
    RLP_ERROR = 0x86
};

enum rlp_fault {
    RLP_FAULT_WATCHDOG = 1u << 0,
    RLP_FAULT_CLAMPED = 1u << 1,
    RLP_FAULT_REJECTED = 1u << 2,
    RLP_FAULT_RATE_LIMITED = 1u << 3
};

enum rlp_error_code {
    RLP_ERR_BAD_VERSION = 1,
    RLP_ERR_UNKNOWN_TYPE = 2,
    RLP_ERR_BAD_LENGTH = 3,
    RLP_ERR_BAD_VALUE = 4,
    RLP_ERR_NOT_ARMED = 5
};

typedef struct {
    float min, max, max_speed;
} rlp_joint_limit;

typedef struct {
    uint8_t protocol_version;
    uint8_t firmware[3];
    uint8_t joint_count;
    uint16_t telemetry_period_ms;
    uint16_t watchdog_ms;
    rlp_joint_limit limits[RLP_MAX_JOINTS];
} rlp_hello_reply;

typedef struct {
    uint8_t count;
    float pos[RLP_MAX_JOINTS];
} rlp_joint_targets;

typedef struct {
    uint8_t host_seq;
    uint32_t time_ms;
} rlp_heartbeat_reply;

typedef struct {
    uint32_t time_ms;
    uint8_t count;
    float pos[RLP_MAX_JOINTS];
    float vel[RLP_MAX_JOINTS];
    uint8_t laser;
    uint8_t ack_seq;
    uint16_t faults;
    uint32_t crc_errors, framing_errors, seq_gaps, rejected, watchdog_trips;
} rlp_telemetry;

typedef struct {
    uint8_t code, about_type, about_seq, detail;
} rlp_error;

/* Payload packers write into `out` (RLP_MAX_PAYLOAD bytes) and return the length.
 * Unpackers return 0, or -1 when the length does not match the message. */
size_t rlp_pack_hello_reply(const rlp_hello_reply *m, uint8_t *out);
size_t rlp_pack_joint_targets(const rlp_joint_targets *m, uint8_t *out);
size_t rlp_pack_laser(uint8_t on, uint8_t *out);
size_t rlp_pack_heartbeat_reply(const rlp_heartbeat_reply *m, uint8_t *out);
size_t rlp_pack_telemetry(const rlp_telemetry *m, uint8_t *out);
size_t rlp_pack_error(const rlp_error *m, uint8_t *out);

int rlp_unpack_hello_reply(const uint8_t *p, size_t len, rlp_hello_reply *m);
int rlp_unpack_joint_targets(const uint8_t *p, size_t len, rlp_joint_targets *m);
int rlp_unpack_laser(const uint8_t *p, size_t len, uint8_t *on);
int rlp_unpack_heartbeat_reply(const uint8_t *p, size_t len, rlp_heartbeat_reply *m);
int rlp_unpack_telemetry(const uint8_t *p, size_t len, rlp_telemetry *m);
int rlp_unpack_error(const uint8_t *p, size_t len, rlp_error *m);

/* Builds the wire bytes of one frame (COBS body + 0x00) into `out` (RLP_MAX_WIRE bytes).
 * Returns the length, or 0 when the payload is too long. */
size_t rlp_frame_encode(uint8_t type, uint8_t seq, const uint8_t *payload, size_t len,
                        uint8_t *out);

/* A frame that passed COBS and CRC. `payload` points into the receiver. */
typedef struct {
    uint8_t version, type, seq;
    const uint8_t *payload;
    size_t len;
} rlp_frame;

/* Streaming receiver: push bytes one at a time; it resynchronizes at every 0x00. */
typedef struct {
    uint8_t stuffed[RLP_MAX_STUFFED];
    uint8_t body[RLP_MAX_STUFFED];
    size_t len;
    int overflow;
    uint32_t crc_errors;
    uint32_t framing_errors;
} rlp_rx;

void rlp_rx_init(rlp_rx *rx);

/* Returns 1 and fills `frame` when `byte` completes a good frame, else 0. */
int rlp_rx_push(rlp_rx *rx, uint8_t byte, rlp_frame *frame);

#ifdef __cplusplus
}
#endif
#endif
