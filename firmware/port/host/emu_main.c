/* brick_emu: the firmware as a process, a brick the host cannot tell from
 * a real one. Host link: a pty (its path printed as "link PATH") or a TCP
 * port ("link socket://127.0.0.1:PORT"), speaking the protocol with the
 * stream framing. Simulator link: two pipes; each control step asks
 * "S" and gets "LEFT RIGHT FRONT REAR NEW_EPISODE" (or "stop"), then
 * reports "D MODE_A MODE_C". Time is simulated: a step moves the clock a
 * whole control period at once; only while a table transfer is under way
 * (or the brick is stopped) does it follow the wall clock, so that the
 * protocol's timeouts mean what they say.
 * --store FILE keeps the brick's persistent memory in a file, as the RCX
 * keeps it across being switched off.
 * Usage: brick_emu --sim-in FD --sim-out FD [--tcp PORT] [--node N] [--seed S] [--store FILE] */
#define _XOPEN_SOURCE 600
#define _DEFAULT_SOURCE
#include <arpa/inet.h>
#include <errno.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <termios.h>
#include <time.h>
#include <unistd.h>

#include "brick_link.h"
#include "hal.h"
#include "hal_mem.h"
#include "stream.h"

static tony_app app;
static brick_link blink;
static stream_rx srx;
static int link_fd = -1, listen_fd = -1, sim_in = -1, sim_out = -1;
static const char *store_path;
static char pending[32]; /* the last step's motors, sent with the next request */
static int pending_len;
static unsigned char outbuf[8192];
static size_t out_len;

static qu32 wall_ms(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (qu32)(ts.tv_sec * 1000 + ts.tv_nsec / 1000000);
}

static void to_brick(void *ctx, const proto_frame *f)
{
    (void)ctx;
    brick_rx(&blink, f);
}

static void flush_out(void)
{
    while (out_len && link_fd >= 0) {
        ssize_t n = write(link_fd, outbuf, out_len);
        if (n <= 0)
            return; /* full (or no reader): try on the next turn */
        memmove(outbuf, outbuf + n, out_len - (size_t)n);
        out_len -= (size_t)n;
    }
}

static void drain_tx(void)
{
    proto_frame f;
    while (out_len + STREAM_MAX <= sizeof outbuf && brick_tx(&blink, &f))
        out_len += stream_encode(&f, outbuf + out_len);
    flush_out();
}

static int read_line(int fd, char *buf, size_t cap)
{
    size_t n = 0;
    while (n + 1 < cap) {
        char c;
        ssize_t r = read(fd, &c, 1);
        if (r <= 0)
            return -1;
        if (c == '\n')
            break;
        buf[n++] = c;
    }
    buf[n] = 0;
    return (int)n;
}

/* One control step with readings from the simulator; 0 when it ends the run. */
static int sim_step(void)
{
    char line[64];
    unsigned l, r, f, b, fresh;
    tony_sense in;
    /* one write per step: the last motors and the next request together */
    memcpy(pending + pending_len, "S\n", 2);
    pending_len += 2;
    if (write(sim_out, pending, (size_t)pending_len) != pending_len || read_line(sim_in, line, sizeof line) < 0) {
        fprintf(stderr, "brick_emu: the simulator went away\n");
        exit(0);
    }
    pending_len = 0;
    if (!strcmp(line, "stop")) {
        blink.running = 0;
        return 0;
    }
    if (sscanf(line, "%u %u %u %u %u", &l, &r, &f, &b, &fresh) != 5) {
        fprintf(stderr, "brick_emu: bad simulator line '%s'\n", line);
        exit(2);
    }
    in.light_left = (qu8)(l > 100 ? 100 : l);
    in.light_right = (qu8)(r > 100 ? 100 : r);
    in.front = (qu8)(f != 0);
    in.rear = (qu8)(b != 0);
    hal_mem_set_sense(&in);
    if (fresh)
        tony_app_new_episode(&app);
    return 1;
}

/* The motors reach the simulator with the next request, before it senses. */
static void report_motors(void)
{
    pending_len = snprintf(pending, sizeof pending - 2, "D %u %u\n", (unsigned)app.motor_a, (unsigned)app.motor_c);
}

static void open_pty(void)
{
    struct termios t;
    int slave;
    link_fd = posix_openpt(O_RDWR | O_NOCTTY);
    if (link_fd < 0 || grantpt(link_fd) || unlockpt(link_fd)) {
        perror("brick_emu: pty");
        exit(1);
    }
    /* Raw from the start, and held open so the host may come and go. */
    slave = open(ptsname(link_fd), O_RDWR | O_NOCTTY);
    if (slave >= 0 && tcgetattr(slave, &t) == 0) {
        cfmakeraw(&t);
        tcsetattr(slave, TCSANOW, &t);
    }
    fcntl(link_fd, F_SETFL, O_NONBLOCK);
    printf("link %s\n", ptsname(link_fd));
}

static void open_tcp(int port)
{
    struct sockaddr_in a;
    int one = 1;
    socklen_t len = sizeof a;
    listen_fd = socket(AF_INET, SOCK_STREAM, 0);
    setsockopt(listen_fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
    memset(&a, 0, sizeof a);
    a.sin_family = AF_INET;
    a.sin_port = htons((unsigned short)port);
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    if (bind(listen_fd, (struct sockaddr *)&a, sizeof a) || listen(listen_fd, 1)) {
        perror("brick_emu: tcp");
        exit(1);
    }
    getsockname(listen_fd, (struct sockaddr *)&a, &len);
    fcntl(listen_fd, F_SETFL, O_NONBLOCK);
    printf("link socket://127.0.0.1:%u\n", (unsigned)ntohs(a.sin_port));
}

static void service_link(int wait_ms)
{
    unsigned char buf[512];
    struct pollfd p;
    ssize_t n;
    if (link_fd < 0 && listen_fd >= 0) {
        int c = accept(listen_fd, 0, 0);
        int one = 1;
        if (c >= 0) {
            fcntl(c, F_SETFL, O_NONBLOCK);
            setsockopt(c, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
            link_fd = c;
        } else if (wait_ms) {
            usleep(1000);
        }
        return;
    }
    if (wait_ms) {
        p.fd = link_fd;
        p.events = POLLIN;
        poll(&p, 1, wait_ms);
    }
    n = read(link_fd, buf, sizeof buf);
    if (n > 0)
        stream_rx_feed(&srx, buf, (qu16)n);
    else if (n == 0 && listen_fd >= 0) { /* the host hung up: wait for the next */
        close(link_fd);
        link_fd = -1;
    }
}

static void load_store(void)
{
    qu16 len;
    qu8 *mem = hal_mem_store(&len);
    FILE *f = store_path ? fopen(store_path, "rb") : 0;
    if (!f)
        return;
    hal_mem_store_set_len((qu16)fread(mem, 1, HAL_MEM_STORE_MAX, f));
    fclose(f);
}

/* Written beside and renamed: a crash never leaves half a store. */
static void save_store(void)
{
    char tmp[1024];
    qu16 len;
    qu8 *mem = hal_mem_store(&len);
    FILE *f;
    if (!store_path || !hal_mem_store_take_dirty())
        return;
    snprintf(tmp, sizeof tmp, "%s.tmp", store_path);
    f = fopen(tmp, "wb");
    if (!f || fwrite(mem, 1, len, f) != len || fclose(f)) {
        fprintf(stderr, "brick_emu: cannot write %s\n", tmp);
        return;
    }
    rename(tmp, store_path);
}

int main(int argc, char **argv)
{
    qc_params p;
    int i, tcp = -1;
    unsigned node = 1;
    unsigned long seed = 1;
    qu32 last_wall;
    for (i = 1; i + 1 < argc; i += 2) {
        if (!strcmp(argv[i], "--sim-in"))
            sim_in = atoi(argv[i + 1]);
        else if (!strcmp(argv[i], "--sim-out"))
            sim_out = atoi(argv[i + 1]);
        else if (!strcmp(argv[i], "--tcp"))
            tcp = atoi(argv[i + 1]);
        else if (!strcmp(argv[i], "--node"))
            node = (unsigned)atoi(argv[i + 1]);
        else if (!strcmp(argv[i], "--seed"))
            seed = strtoul(argv[i + 1], 0, 0);
        else if (!strcmp(argv[i], "--store"))
            store_path = argv[i + 1];
    }
    if (sim_in < 0 || sim_out < 0) {
        fprintf(stderr, "usage: brick_emu --sim-in FD --sim-out FD [--tcp PORT] [--node N] [--seed S]\n");
        return 2;
    }
    hal_init();
    load_store();
    tony_app_default_params(&p, (qu32)seed);
    tony_app_init(&app, &p, TONY_APP_TOLERANCE, TONY_APP_PERIOD_MS);
    brick_init(&blink, &app, (qu8)node, 64, 0);
    stream_rx_init(&srx, to_brick, 0);
    if (tcp >= 0)
        open_tcp(tcp);
    else
        open_pty();
    fflush(stdout);
    last_wall = wall_ms();
    for (;;) {
        qu32 now = wall_ms();
        int busy = isotp_tx_busy(&blink.tp) || blink.tp.rx_state || blink.tx_count > 2;
        int due = blink.running && (qs32)(hal_now_ms() - app.next_ms) >= 0;
        service_link(0);
        if (blink.running && !busy) {
            /* simulated time: jump to the next step */
            if (!due)
                hal_mem_set_time(app.next_ms);
            if (sim_step()) {
                qu32 before = app.steps;
                brick_poll(&blink);
                if (app.steps != before)
                    report_motors();
            }
        } else {
            hal_mem_set_time(hal_now_ms() + (now - last_wall));
            brick_poll(&blink);
        }
        last_wall = now;
        save_store();
        drain_tx();
        if (!blink.running && !blink.tx_count)
            service_link(1);
    }
}
