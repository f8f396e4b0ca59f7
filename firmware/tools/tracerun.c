/* Replays a trace-learner vector script (qtrace.c, qvalue.c) and prints one
 * line per command; host/brickrl/trace_vectors.py runs the same scripts on
 * the mirror. Built for the host (ASan + UBSan) and for ARM (qemu-arm).
 * Commands (firmware/SPEC.md, "Trace vector scripts"):
 *   tinit NS NA CAP ALGO ROUND ALPHA GAMMA EPS LAMBDA KIND SHIFT SEED
 *   tparams ALGO ROUND ALPHA GAMMA EPS LAMBDA KIND SHIFT SEED
 *   tfill V | tstep S R T | tepisode | tgreedy S | tdump
 *   vinit NS CAP EPCAP ALGO ROUND ALPHA GAMMA LAMBDA KIND SHIFT SEED
 *   vparams ALGO ROUND ALPHA GAMMA LAMBDA KIND SHIFT SEED
 *   vfill V | vstep S R T | vepisode | vdump */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "crc16.h"
#include "qcore.h"
#include "qtrace.h"
#include "qvalue.h"

#define MAX_CELLS 4096
#define MAX_ACTIVE 256
#define MAX_EPISODE 512

static qs8 tq[MAX_CELLS];
static qu8 ttr[MAX_CELLS];
static qu16 tact[MAX_ACTIVE];
static qt_core tc;
static qu8 t_ready;

static qs8 vv[MAX_CELLS];
static qu8 vtr[MAX_CELLS];
static qu16 vact[MAX_ACTIVE];
static qu16 ep_s[MAX_EPISODE];
static qs16 ep_r[MAX_EPISODE];
static qv_core vc;
static qu8 v_ready;

static char line[512];

static long arg(char **cursor)
{
    char *end;
    long v = strtol(*cursor, &end, 0);
    *cursor = end;
    return v;
}

static void read_tparams(char **cur, qt_params *p)
{
    p->algo = (qu8)arg(cur);
    p->rounding = (qu8)arg(cur);
    p->alpha = (qu8)arg(cur);
    p->gamma = (qu8)arg(cur);
    p->epsilon = (qu8)arg(cur);
    p->lambda = (qu8)arg(cur);
    p->trace_kind = (qu8)arg(cur);
    p->reward_shift = (qs8)arg(cur);
    p->seed = (qu32)strtoul(*cur, cur, 0);
}

static void read_vparams(char **cur, qv_params *p)
{
    p->algo = (qu8)arg(cur);
    p->rounding = (qu8)arg(cur);
    p->alpha = (qu8)arg(cur);
    p->gamma = (qu8)arg(cur);
    p->lambda = (qu8)arg(cur);
    p->trace_kind = (qu8)arg(cur);
    p->reward_shift = (qs8)arg(cur);
    p->seed = (qu32)strtoul(*cur, cur, 0);
}

/* name CRC(values) N_ACTIVE LIST VALUES TRACES; LIST is the active cells in
 * list order (4 hex digits each), "-" when empty */
static void dump(const char *name, const qt_traces *t)
{
    qu16 i;
    printf("%s %04x %u ", name,
           (unsigned)crc16_update(CRC16_INIT, (const qu8 *)t->value, t->n_cells),
           (unsigned)t->n_active);
    for (i = 0; i < t->n_active; i++)
        printf("%04x", (unsigned)t->active[i]);
    printf("%s ", t->n_active ? "" : "-");
    for (i = 0; i < t->n_cells; i++)
        printf("%02x", (unsigned)(qu8)t->value[i]);
    printf(" ");
    for (i = 0; i < t->n_cells; i++)
        printf("%02x", t->trace ? (unsigned)t->trace[i] : 0u);
    printf("\n");
}

static void command(char *cur)
{
    char name[16];
    int rc, k = 0;
    while (*cur == ' ')
        cur++;
    while (*cur && *cur != ' ' && *cur != '\n' && k < 15)
        name[k++] = *cur++;
    name[k] = 0;
    if (k == 0 || name[0] == '#')
        return;
    if (!strcmp(name, "tinit")) {
        qt_params p;
        long ns = arg(&cur), na = arg(&cur), cap = arg(&cur);
        read_tparams(&cur, &p);
        if (ns < 1 || na < 1 || na > 255 || ns * na > MAX_CELLS || cap < 1 || cap > MAX_ACTIVE)
            rc = QC_E_SHAPE;
        else
            rc = qt_init(&tc, tq, ttr, tact, (qu16)cap, (qu16)ns, (qu8)na, &p);
        if (rc == QC_OK) {
            qt_clear_table(&tc);
            t_ready = 1;
        }
        printf("tinit %d\n", rc);
    } else if (!strcmp(name, "tparams")) {
        qt_params p;
        read_tparams(&cur, &p);
        printf("tparams %d\n", t_ready ? qt_set_params(&tc, &p) : QC_E_NULL);
    } else if (!strcmp(name, "tfill")) {
        qu16 i;
        qs8 v = (qs8)arg(&cur);
        for (i = 0; t_ready && i < tc.t.n_cells; i++)
            tq[i] = v;
        printf("tfill\n");
    } else if (!strcmp(name, "tstep")) {
        qu8 a = 0xFF, e = 0xFF;
        long s = arg(&cur), r = arg(&cur), t = arg(&cur);
        if (!t_ready)
            rc = QC_E_NULL;
        else if (s < 0 || s > 0xFFFF)
            rc = QC_E_STATE;
        else
            rc = qt_step(&tc, (qu16)s, (qs16)r, (qu8)t, &a, &e);
        if (a == 0xFF)
            printf("tstep %d - -\n", rc);
        else
            printf("tstep %d %u %u\n", rc, (unsigned)a, (unsigned)e);
    } else if (!strcmp(name, "tepisode")) {
        if (t_ready)
            qt_episode_start(&tc);
        printf("tepisode\n");
    } else if (!strcmp(name, "tgreedy")) {
        long s = arg(&cur);
        if (!t_ready || s < 0 || s >= tc.n_states)
            printf("tgreedy %d\n", QC_E_STATE);
        else
            printf("tgreedy 0 %u\n", (unsigned)qt_greedy(&tc, (qu16)s));
    } else if (!strcmp(name, "tdump")) {
        if (t_ready)
            dump("tdump", &tc.t);
        else
            printf("tdump -\n");
    } else if (!strcmp(name, "vinit")) {
        qv_params p;
        long ns = arg(&cur), cap = arg(&cur), epcap = arg(&cur);
        read_vparams(&cur, &p);
        if (ns < 1 || ns > MAX_CELLS || cap < 0 || cap > MAX_ACTIVE || epcap < 0 || epcap > MAX_EPISODE)
            rc = QC_E_SHAPE;
        else
            rc = qv_init(&vc, vv, cap ? vtr : 0, cap ? vact : 0, (qu16)cap,
                         epcap ? ep_s : 0, epcap ? ep_r : 0, (qu16)epcap, (qu16)ns, &p);
        if (rc == QC_OK) {
            qv_fill(&vc, 0);
            v_ready = 1;
        }
        printf("vinit %d\n", rc);
    } else if (!strcmp(name, "vparams")) {
        qv_params p;
        read_vparams(&cur, &p);
        printf("vparams %d\n", v_ready ? qv_set_params(&vc, &p) : QC_E_NULL);
    } else if (!strcmp(name, "vfill")) {
        qs8 v = (qs8)arg(&cur);
        if (v_ready)
            qv_fill(&vc, v);
        printf("vfill\n");
    } else if (!strcmp(name, "vstep")) {
        long s = arg(&cur), r = arg(&cur), t = arg(&cur);
        if (!v_ready)
            rc = QC_E_NULL;
        else if (s < 0 || s > 0xFFFF)
            rc = QC_E_STATE;
        else
            rc = qv_step(&vc, (qu16)s, (qs16)r, (qu8)t);
        printf("vstep %d\n", rc);
    } else if (!strcmp(name, "vepisode")) {
        if (v_ready)
            qv_episode_start(&vc);
        printf("vepisode\n");
    } else if (!strcmp(name, "vdump")) {
        if (v_ready)
            dump("vdump", &vc.t);
        else
            printf("vdump -\n");
    } else {
        printf("error unknown-command %s\n", name);
    }
}

int main(void)
{
    while (fgets(line, sizeof line, stdin))
        command(line);
    return 0;
}
