/* A CAN-shaped frame: 11-bit id and up to 64 data bytes (CAN FD sizes on
 * byte streams, 8 on a classic bus). Every transport carries these. */
#ifndef FRAME_H
#define FRAME_H

#include "qtypes.h"

#define FRAME_MAX_DATA 64
#define FRAME_MAX_ID 0x7FF

typedef struct {
    qu16 id;
    qu8 len;
    qu8 data[FRAME_MAX_DATA];
} proto_frame;

typedef void (*frame_sink)(void *ctx, const proto_frame *f);

#endif
