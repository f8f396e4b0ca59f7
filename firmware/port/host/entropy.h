#ifndef ENTROPY_H
#define ENTROPY_H

#include "qtypes.h"

/* n bytes from the kernel's random source (brick_link.entropy). */
void host_entropy(qu8 *out, qu16 n);

#endif
