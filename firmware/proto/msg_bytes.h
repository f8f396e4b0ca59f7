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
#define SIZE(M, S) BRICKRL_MSGS_##M##_##S##_SIZE
/* Every signal is read and written at its width from the DBC, so a width
 * change follows: a one-byte signal is one store or load (the condition
 * is a constant), a wider one goes through msg_put / msg_get. */
#define PUT(buf, M, S, v)                                                                                  \
    (SIZE(M, S) == 1 ? (void)((buf)[AT(M, S)] = (qu8)(v))                                                  \
                     : msg_put((buf) + AT(M, S), (qu32)(v), SIZE(M, S)))
#define GET(d, M, S) (SIZE(M, S) == 1 ? (qu32)(d)[AT(M, S)] : msg_get((d) + AT(M, S), SIZE(M, S)))
/* A signal the code keeps in a byte (a core parameter, a sequence number):
 * if the DBC makes it wider the build fails, and gcc's message names the
 * signal ("M_S_is_wider_than_the_byte_the_code_keeps") and the line. */
#define BYTE_WIDE(M, S) (0 * sizeof(struct { int M##_##S##_is_wider_than_the_byte_the_code_keeps : (SIZE(M, S) == 1) ? 1 : -1; }))
#define GET8(d, M, S) ((qu8)((d)[AT(M, S)] + BYTE_WIDE(M, S)))
#define LENGTH(M) BRICKRL_MSGS_##M##_LENGTH
/* A field under a byte, in its place in the byte AT(M, S): OR the fields
 * that share a byte together. */
#define BITS(M, S, v) ((qu8)(((v) & BRICKRL_MSGS_##M##_##S##_MASK) << BRICKRL_MSGS_##M##_##S##_SHIFT))
/* The n signals the code below a MESSAGE_HAS line reads or writes, k of
 * them kept in signed types (each named by a SIGNED_IN_CODE line): a DBC
 * that gains or loses a signal, or makes one signed or unsigned, fails the
 * build naming the message (and the signal) until the code follows. */
#define MESSAGE_HAS(M, n, k)                                                                               \
    typedef char M##_code_follows_the_dbc[(BRICKRL_MSGS_##M##_SIGNALS == (n)) ? 1 : -1];                  \
    typedef char M##_signed_signals_differ_from_the_code[(BRICKRL_MSGS_##M##_SIGNED_SIGNALS == (k)) ? 1 : -1]
#define SIGNED_IN_CODE(M, S) typedef char M##_##S##_is_signed_in_the_code_not_in_the_dbc[BRICKRL_MSGS_##M##_##S##_SIGNED ? 1 : -1]
#define FRAME_ID(M) BRICKRL_MSGS_##M##_FRAME_ID

void msg_put(qu8 *p, qu32 v, qu8 n);
qu32 msg_get(const qu8 *p, qu8 n);

#endif
