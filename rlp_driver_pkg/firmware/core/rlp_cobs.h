/* COBS byte stuffing: the encoded bytes hold no 0x00, so 0x00 can delimit frames. */
#ifndef RLP_COBS_H
#define RLP_COBS_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* Room the encoding of `len` bytes needs (without the delimiter). */
#define RLP_COBS_MAX(len) ((len) + (len) / 254u + 1u)

/* Encodes `len` bytes into `out` (at least RLP_COBS_MAX(len) bytes); returns the length. */
size_t rlp_cobs_encode(const uint8_t *in, size_t len, uint8_t *out);

/* Decodes `len` stuffed bytes (no delimiter) into `out` (at least `len` bytes).
 * Returns the decoded length, or -1 when the input is not valid COBS. */
long rlp_cobs_decode(const uint8_t *in, size_t len, uint8_t *out);

#ifdef __cplusplus
}
#endif
#endif
