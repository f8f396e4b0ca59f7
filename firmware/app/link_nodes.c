/* link_nodes.c: node ids -- which other bricks answer on the bus, and which
 * frames are this brick's
 * One part of brick_link.c, which includes it: the brick's end of the
 * protocol is one translation unit, so its helpers stay static and the
 * RCX build (gcc 3.4, unit at a time) inlines them as before. */
#ifndef BRICK_LINK_UNIT
#error "link_nodes.c is part of brick_link.c: compile that, not this"
#endif

/* Node n's bit in a heard map: bit n & 7 of byte n / 8. */
static inline qu8 node_bit(qu8 n) __attribute__((always_inline));
static inline qu8 node_bit(qu8 n)
{
    return (qu8)(1u << (n & 7));
}

/* Another brick was heard on node n lately. */
static int heard(const brick_link *b, qu8 n)
{
    return ((b->heard[0][n >> 3] | b->heard[1][n >> 3]) & node_bit(n)) != 0;
}

/* Other bricks' Status heartbeats and Pongs: which ids answer on the bus. */
static void overhear(brick_link *b, const proto_frame *f)
{
    qu8 n = f->data[0];
    if ((f->id == FRAME_ID(STATUS) || f->id == FRAME_ID(PONG)) && f->len >= 1 && n <= PROTO_MAX_NODE)
        b->heard[0][n >> 3] |= node_bit(n);
}


static int for_me(const brick_link *b, const proto_frame *f)
{
    return f->len >= 1 && (f->data[0] == b->node || f->data[0] == PROTO_BROADCAST_NODE);
}
