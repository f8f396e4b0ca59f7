#ifndef LINK_RCX_H
#define LINK_RCX_H

#include "frame.h"

/* The sender task's stack (link_rcx.c), from brickOS's heap: counted in the
 * program's RAM budget beside makelx's 1 KB (tests/test_targets.py). */
#define LINK_RCX_SENDER_STACK 256

/* Installs the packet handler and starts the sender task; -1 when brickOS
 * has no memory for its stack. */
int link_rcx_init(void);
/* A frame the host sent, if one came; 0 otherwise. */
int link_rcx_recv(proto_frame *f);
/* 1 while the sender is idle: link_rcx_send would take a frame now. */
int link_rcx_ready(void);
/* Hands one frame to the sender and returns at once (0: the sender was
 * busy, or the frame cannot be encoded); the sender writes it, trying a
 * few times. */
int link_rcx_send(const proto_frame *f);
/* The program is ending: the sender stops after what it is writing. */
void link_rcx_close(void);

#endif
