#ifndef LINK_RCX_H
#define LINK_RCX_H

#include "frame.h"

void link_rcx_init(void);
int link_rcx_recv(proto_frame *f);
int link_rcx_send(const proto_frame *f);

#endif
