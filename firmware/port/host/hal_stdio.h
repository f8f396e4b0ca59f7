#ifndef HAL_STDIO_H
#define HAL_STDIO_H

#include "tony.h"

void hal_stdio_set(const tony_sense *in);

#endif
