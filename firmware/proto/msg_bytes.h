/* Bus messages as bytes: the brick writes and reads each signal where
 * brickrl_msgs.h (generated from the DBC) says it lives. Signals are whole
 * little-endian bytes (DBC @1) from a byte boundary, or a field under a
 * byte with its _MASK and _SHIFT inside that byte (several may share one);
 * gen.py refuses anything else. */
#ifndef MSG_BYTES_H
#define MSG_BYTES_H

#include "brickrl_msgs.h"
#include "qtypes.h"

/* The byte where signal S of message M starts: AT(PONG, SEQ). */
#define AT(M, S) BRICKRL_MSGS_##M##_##S##_BYTE
/* Multi-byte signals, by their width from the DBC. */
#define PUT(buf, M, S, v) msg_put((buf) + AT(M, S), (qu32)(v), BRICKRL_MSGS_##M##_##S##_SIZE)
#define GET(buf, M, S) msg_get((buf) + AT(M, S), BRICKRL_MSGS_##M##_##S##_SIZE)
#define LENGTH(M) BRICKRL_MSGS_##M##_LENGTH
/* A field under a byte, in its place in the byte AT(M, S): OR the fields
 * that share a byte together. */
#define BITS(M, S, v) ((qu8)(((v) & BRICKRL_MSGS_##M##_##S##_MASK) << BRICKRL_MSGS_##M##_##S##_SHIFT))
/* The signals the code below a MESSAGE_HAS line reads or writes: a DBC that
 * gains or loses one fails the build until the code follows. */
#define MESSAGE_HAS(M, n) typedef char M##_code_follows_the_dbc[(BRICKRL_MSGS_##M##_SIGNALS == (n)) ? 1 : -1]
#define FRAME_ID(M) BRICKRL_MSGS_##M##_FRAME_ID

void msg_put(qu8 *p, qu32 v, qu8 n);
qu32 msg_get(const qu8 *p, qu8 n);

#endif
