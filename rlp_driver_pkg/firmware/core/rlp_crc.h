/* CRC-16/CCITT-FALSE (poly 0x1021, init 0xFFFF, no reflection, no final xor). */
#ifndef RLP_CRC_H
#define RLP_CRC_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define RLP_CRC_INIT 0xFFFFu

/* Continues `crc` over `len` bytes; start with RLP_CRC_INIT. */
uint16_t rlp_crc16(uint16_t crc, const uint8_t *data, size_t len);

#ifdef __cplusplus
}
#endif
#endif
