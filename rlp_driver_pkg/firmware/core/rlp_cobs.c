#include "rlp_cobs.h"

size_t rlp_cobs_encode(const uint8_t *in, size_t len, uint8_t *out)
{
    size_t code_at = 0, n = 1, i;
    uint8_t code = 1;

    for (i = 0; i < len; i++) {
        if (in[i] != 0) {
            out[n++] = in[i];
            code++;
        }
        if (in[i] == 0 || code == 0xFF) {
            out[code_at] = code;
            code = 1;
            /* A full block at the very end needs no empty block after it. */
            if (in[i] != 0 && i + 1 == len)
                return n;
            code_at = n++;
        }
    }
    out[code_at] = code;
    return n;
}

long rlp_cobs_decode(const uint8_t *in, size_t len, uint8_t *out)
{
    size_t i = 0, n = 0, end;
    uint8_t code;

    while (i < len) {
        code = in[i];
        end = i + code;
        if (code == 0 || end > len)
            return -1;
        for (i++; i < end; i++) {
            if (in[i] == 0)
                return -1;
            out[n++] = in[i];
        }
        if (code < 0xFF && i < len)
            out[n++] = 0;
    }
    return (long)n;
}
