/* Instruction-count benchmark: N select+update steps on the 24x9 table
 * with a fixed pseudo-random transition stream. Run under callgrind;
 * the per-step count is (total - total at N=0) / N. */
#include <stdio.h>
#include <stdlib.h>

#include "qcore.h"
#include "qrng.h"

static qs8 table[24 * 9];

int main(int argc, char **argv)
{
    qc_core c;
    qc_params p = {QC_QLEARN, QC_ROUND_FLOOR, 115, 128, 38, 1};
    unsigned long i, n = argc > 1 ? strtoul(argv[1], 0, 10) : 100000;
    qu32 env = 12345;
    qu8 a = 0, e;
    long sum = 0;
    if (argc > 2)
        p.algo = (qu8)atoi(argv[2]);
    if (argc > 3)
        p.rounding = (qu8)atoi(argv[3]);
    if (qc_init(&c, table, 24, 9, &p))
        return 2;
    qc_clear_table(&c);
    for (i = 0; i < n; i++) {
        qu32 x = qrng_next(&env);
        qc_step(&c, (qu8)((x >> 8) % 24), (qs8)((x & 7) - 4), 0, &a, &e);
        sum += a;
    }
    printf("%ld\n", sum);
    return 0;
}
