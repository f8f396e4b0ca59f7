/* <stdint.h> for the generated codecs: the real one where the compiler has
 * it, typedefs from qtypes.h on gcc 3.4 (RCX), which ships none. */
#ifndef PROTO_STDINT_H
#define PROTO_STDINT_H

#if defined(__STDC_VERSION__) && __STDC_VERSION__ >= 199901L
#include <stdint.h>
#else
#include "qtypes.h"
typedef qu8 uint8_t;
typedef qs8 int8_t;
typedef qu16 uint16_t;
typedef qs16 int16_t;
typedef qu32 uint32_t;
typedef qs32 int32_t;
#endif

#endif
