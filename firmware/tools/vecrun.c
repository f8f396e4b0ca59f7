/* Replays a vector script on the core and prints one line per command.
 * Built for the host and for ARM (under qemu-arm); the Python mirror reads
 * the same scripts (host/brickrl/vectors.py), so the three outputs can be
 * diffed byte for byte. Commands are listed in firmware/SPEC.md. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "crc16.h"
#include "qcore.h"
#include "seek.h" /* and tony.h */

#define MAX_CELLS 4096
#define LINE_MAX_LEN (2 * MAX_CELLS + 64)

static qs8 table[MAX_CELLS];
static qc_core core;
static tony_task task;
static qu8 task_id; /* TONY_TASK_TONY after `tony TOL`, _SEEK after `seek TOL`, _REFLEX after `reflex TOL` */
static char line[LINE_MAX_LEN];

static long arg(char **cursor)
{
    char *end;
    long v = strtol(*cursor, &end, 0);
    *cursor = end;
    return v;
}

static int hexval(char ch)
{
    if (ch >= '0' && ch <= '9')
        return ch - '0';
    if (ch >= 'a' && ch <= 'f')
        return ch - 'a' + 10;
    if (ch >= 'A' && ch <= 'F')
        return ch - 'A' + 10;
    return -1;
}

static void read_params(char **cur, qc_params *p)
{
    p->algo = (qu8)arg(cur);
    p->rounding = (qu8)arg(cur);
    p->alpha = (qu8)arg(cur);
    p->gamma = (qu8)arg(cur);
    p->epsilon = (qu8)arg(cur);
    p->seed = (qu32)strtoul(*cur, cur, 0);
}

static void dump(void)
{
    qu16 i, n = (qu16)core.n_states * core.n_actions;
    printf("dump %u %u %04x ", (unsigned)core.n_states,
           (unsigned)core.n_actions,
           (unsigned)crc16_update(CRC16_INIT, (const qu8 *)table, n));
    for (i = 0; i < n; i++)
        printf("%02x", (unsigned)(qu8)table[i]);
    printf("\n");
}

/* All digits are checked before the first byte is written: a bad line
 * leaves the table as it was. */
static void load_table(char *hex)
{
    qu16 i, n = (qu16)core.n_states * core.n_actions;
    while (*hex == ' ')
        hex++;
    for (i = 0; i < 2 * n; i++) {
        if (hexval(hex[i]) < 0) {
            printf("table %d\n", QC_E_SHAPE);
            return;
        }
    }
    for (i = 0; i < n; i++)
        table[i] = (qs8)(qu8)(hexval(hex[2 * i]) * 16 + hexval(hex[2 * i + 1]));
    printf("table 0\n");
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
    if (!strcmp(name, "init")) {
        qc_params p;
        long ns = arg(&cur), na = arg(&cur);
        read_params(&cur, &p);
        if (ns < 0 || na < 0 || ns * na > MAX_CELLS || ns > 255 || na > 255)
            rc = QC_E_SHAPE;
        else
            rc = qc_init(&core, table, (qu8)ns, (qu8)na, &p);
        if (rc == QC_OK)
            qc_clear_table(&core);
        printf("init %d\n", rc);
    } else if (!strcmp(name, "params")) {
        qc_params p;
        read_params(&cur, &p);
        printf("params %d\n", qc_set_params(&core, &p));
    } else if (!strcmp(name, "table")) {
        load_table(cur);
    } else if (!strcmp(name, "step") || !strcmp(name, "select")) {
        qu8 a = 0xFF, e = 0xFF;
        long s = arg(&cur);
        if (name[1] == 't') {
            long r = arg(&cur), t = arg(&cur);
            rc = qc_step(&core, (qu8)s, (qs8)r, (qu8)t, &a, &e);
        } else {
            rc = qc_select(&core, (qu8)s, &a, &e);
        }
        if (a == 0xFF)
            printf("%s %d - -\n", name, rc);
        else
            printf("%s %d %u %u\n", name, rc, (unsigned)a, (unsigned)e);
    } else if (!strcmp(name, "update")) {
        long s = arg(&cur), a = arg(&cur), r = arg(&cur);
        long s2 = arg(&cur), a2 = arg(&cur), t = arg(&cur);
        printf("update %d\n", qc_update(&core, (qu8)s, (qu8)a, (qs8)r,
                                        (qu8)s2, (qu8)a2, (qu8)t));
    } else if (!strcmp(name, "episode")) {
        qc_episode_start(&core);
        printf("episode\n");
    } else if (!strcmp(name, "greedy")) {
        long s = arg(&cur);
        if (s < 0 || s >= core.n_states)
            printf("greedy %d\n", QC_E_STATE);
        else
            printf("greedy 0 %u\n", (unsigned)qc_greedy(&core, (qu8)s));
    } else if (!strcmp(name, "dump")) {
        dump();
    } else if (!strcmp(name, "tony") || !strcmp(name, "seek") || !strcmp(name, "reflex")) {
        task_id = name[0] == 's' ? TONY_TASK_SEEK : name[0] == 'r' ? TONY_TASK_REFLEX : TONY_TASK_TONY;
        tony_init(&task, (qu8)arg(&cur));
        printf("%s\n", name);
    } else if (!strcmp(name, "observe")) {
        tony_sense in;
        qs8 r;
        qu8 s;
        in.light_left = (qu8)arg(&cur);
        in.light_right = (qu8)arg(&cur);
        in.front = (qu8)arg(&cur);
        in.rear = (qu8)arg(&cur);
        s = tony_task_observe(&task, &in, &r, task_id);
        printf("observe %u %d\n", (unsigned)s, (int)r);
    } else if (!strcmp(name, "act")) {
        qu8 ma, mc;
        qu8 a = (qu8)arg(&cur);
        tony_act(&task, a);
        tony_motors(a, &ma, &mc);
        printf("act %u %u\n", (unsigned)ma, (unsigned)mc);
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
