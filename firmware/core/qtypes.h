/* Fixed-width integer names for every target.
 * The RCX toolchain (h8300-hms-gcc 3.4.6) ships no <stdint.h> and has a
 * 16-bit int, so widths are derived from <limits.h> instead. */
#ifndef QTYPES_H
#define QTYPES_H

#include <limits.h>

typedef signed char qs8;
typedef unsigned char qu8;

#if UINT_MAX == 0xFFFFu
typedef int qs16;
typedef unsigned int qu16;
typedef long qs32;
typedef unsigned long qu32;
#else
typedef short qs16;
typedef unsigned short qu16;
typedef int qs32;
typedef unsigned int qu32;
#endif

/* A wrong width fails the build here rather than corrupting tables later. */
typedef char qtypes_u16_is_16_bits[(sizeof(qu16) == 2) ? 1 : -1];
typedef char qtypes_u32_is_32_bits[(sizeof(qu32) == 4) ? 1 : -1];

#endif
