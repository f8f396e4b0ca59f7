/* Entropy for pairing's secrets and codes on the host ports: the kernel's
 * (getrandom), never the core's PRNG, whose 32-bit seed a listener could
 * search. Blocks until the kernel has enough at boot; exits on failure
 * rather than pair with a weak secret. */
#include <stdio.h>
#include <stdlib.h>
#include <sys/random.h>

#include "entropy.h"

void host_entropy(qu8 *out, qu16 n)
{
    while (n) {
        ssize_t got = getrandom(out, n, 0);
        if (got <= 0) {
            perror("getrandom");
            exit(70);
        }
        out += got;
        n = (qu16)(n - got);
    }
}
