/* brick_emu: the firmware as a process, a brick the host cannot tell from
 * a real one. Host link: a pty (its path printed as "link PATH") or a TCP
 * port ("link socket://127.0.0.1:PORT"), speaking the protocol with the
 * stream framing, or with --lnp in LNP integrity packets as the RCX does
 * over IR (the host's brickrl-lnp; the brick skips the tower's keepalive
 * bytes and ignores the echo of its own frames). Simulator link: two pipes; each control step asks
 * "S" and gets "LEFT RIGHT FRONT REAR NEW_EPISODE" (or "stop"), then
 * reports "D MODE_A MODE_C".
 * Time, by default simulated: a step moves the clock a whole control period
 * at once; while the link is busy (a table transfer under way, replies
 * backed up, unsolicited frames waiting for the line) or the brick is
 * stopped it follows the wall clock, so that the protocol's timeouts and
 * the host's window (HostWindowMs) mean what they say, and the simulation
 * waits: a control step never runs on readings the simulator did not give.
 * --realtime: the brick's clock is the wall clock and a step is due every
 * control period, as on a real brick, whatever the link does; the
 * simulator still answers each step's readings.
 * --air-baud B [--air-bits N] (default 11, 8O1): the transmitter is a UART:
 * after a frame of n bytes it starts no other for n*N/B s. --quiet-ms Q
 * (default 12 byte times with --air-baud, else 0): listen before talk, no
 * frame starts within Q ms of a byte heard on the link. Writes never block
 * and never hold up a control step.
 * --telemetry-every N: Telemetry every N steps (the DBC's
 * TelemetryEverySteps unless given; 0: none).
 * --store FILE keeps the brick's persistent memory in a file, as the RCX
 * keeps it across being switched off.
 * On SIGTERM, or when the simulator goes away, it prints one line and exits:
 *   stats steps N first_ms F last_ms L clock_ms C ms R frames K bytes B air_us A air_ms A' late_max_ms M tags T
 * steps run, the brick clock at the first and the last of them and at the
 * end, the brick-clock time it was running, frames and bytes sent, the
 * transmitter's busy time in us and ms (0 without --air-baud), and the
 * latest a step ran after it was due.
 * --key HEX (32 hex digits): the pairing key built into the program, taken
 * when the store holds no pairing of its own; --key-file FILE reads it from
 * a file (kept out of the process list). --pair-open: a hand on the brick
 * the whole run, so a host's Pair is taken.
 *
 * Usage: brick_emu --sim-in FD --sim-out FD [--tcp PORT] [--node N] [--seed S] [--store FILE]
 *        [--lnp] [--realtime] [--air-baud B] [--air-bits N] [--quiet-ms Q] [--telemetry-every N]
 *        [--key HEX | --key-file FILE] [--pair-open] */
#define _XOPEN_SOURCE 600
#define _DEFAULT_SOURCE
#include <arpa/inet.h>
#include <errno.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <termios.h>
#include <time.h>
#include <unistd.h>

#include "brick_link.h"
#include "entropy.h"
#include "hal.h"
#include "hal_mem.h"
#include "lnp_frame.h"
#include "stream.h"

static tony_app app;
static brick_link blink;
static stream_rx srx;
static lnp_rx lrx;
static int lnp; /* 1: LNP framing on the host link */
static int link_fd = -1, listen_fd = -1, sim_in = -1, sim_out = -1;
static const char *store_path;
static char pending[32]; /* the last step's motors, sent with the next request */
static int pending_len;
static unsigned char outbuf[8192];
static size_t out_len;

static int realtime;
static long air_baud, air_bits = 11;
static long long quiet_us = -1; /* -1: the default */
static long long t0_us, tx_free_us, last_rx_us;
static volatile sig_atomic_t stopping;
static struct {
    unsigned long steps, first_ms, last_ms, frames, bytes, late_max_ms, run_ms;
    unsigned long long air_us;
} stats;

static int rx_ended = 1;

/* A quiet line: 12 byte times of the modelled link, 20 ms on a fast one. */
static long long idle_us(void)
{
    return air_baud ? 12LL * air_bits * 1000000 / air_baud : 20000;
}

static long long now_us(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (long long)ts.tv_sec * 1000000 + ts.tv_nsec / 1000;
}

static qu32 wall_ms(void)
{
    return (qu32)(now_us() / 1000);
}

static void on_term(int sig)
{
    (void)sig;
    stopping = 1;
}

static void finish(int code)
{
    printf("stats steps %lu first_ms %lu last_ms %lu clock_ms %lu ms %lu frames %lu bytes %lu air_us %llu air_ms %llu "
           "late_max_ms %lu tags %lu\n",
           stats.steps, stats.first_ms, stats.last_ms, (unsigned long)hal_now_ms(), stats.run_ms, stats.frames,
           stats.bytes, stats.air_us, stats.air_us / 1000, stats.late_max_ms, (unsigned long)blink.tags_checked);
    fflush(stdout);
    exit(code);
}

static void to_brick(void *ctx, const proto_frame *f)
{
    (void)ctx;
    brick_rx(&blink, f);
}

/* A TCP host gone (reset, or hung up): wait for the next, which must not
 * get the rest of a frame meant for this one. */
static void drop_host(void)
{
    close(link_fd);
    link_fd = -1;
    out_len = 0;
}

static void flush_out(void)
{
    while (out_len && link_fd >= 0) {
        ssize_t n = write(link_fd, outbuf, out_len);
        if (n < 0 && listen_fd >= 0 && (errno == EPIPE || errno == ECONNRESET)) {
            drop_host();
            return;
        }
        if (n <= 0)
            return; /* full (or no reader): try on the next turn */
        memmove(outbuf, outbuf + n, out_len - (size_t)n);
        out_len -= (size_t)n;
    }
}

/* Realtime: the brick's clock is the wall clock since the start. */
static void sync_clock(void)
{
    if (realtime)
        hal_mem_set_time((qu32)((now_us() - t0_us) / 1000));
}

#define ENCODED_MAX (LNP_MAX > STREAM_MAX ? LNP_MAX : STREAM_MAX)

static size_t encode(const proto_frame *f, unsigned char *out)
{
    return lnp ? lnp_encode(f, out) : stream_encode(f, out);
}

static void count_frame(size_t n)
{
    stats.frames++;
    stats.bytes += (unsigned long)n;
}

/* Without a transmitter model: every frame the brick has, at once. With
 * one: a frame when the last one's air time is over and the line has been
 * quiet; brick_tx is asked only then, so it picks what goes first. */
static void transmit(void)
{
    proto_frame f;
    long long now;
    size_t n;
    flush_out();
    if (!air_baud && !quiet_us) {
        while (out_len + ENCODED_MAX <= sizeof outbuf && brick_tx(&blink, &f)) {
            n = encode(&f, outbuf + out_len);
            out_len += n;
            count_frame(n);
        }
        flush_out();
        return;
    }
    now = now_us();
    if (out_len || now < tx_free_us || now - last_rx_us < quiet_us || !brick_tx(&blink, &f))
        return;
    n = encode(&f, outbuf);
    out_len = n;
    count_frame(n);
    if (air_baud) {
        long long air = (long long)n * air_bits * 1000000 / air_baud;
        tx_free_us = now + air;
        stats.air_us += (unsigned long long)air;
    }
    flush_out();
}

/* Frames the brick would send (replies, or unsolicited ones it holds). */
static int tx_pending(void)
{
    return blink.tx_count || blink.unsol;
}

static int read_line(int fd, char *buf, size_t cap)
{
    size_t n = 0;
    while (n + 1 < cap) {
        char c;
        ssize_t r = read(fd, &c, 1);
        if (r < 0 && errno == EINTR && !stopping)
            continue;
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
        if (!stopping)
            fprintf(stderr, "brick_emu: the simulator went away\n");
        finish(0);
    }
    pending_len = 0;
    if (!strcmp(line, "stop")) {
        blink.running = 0; /* not brick_control's stop: its motor command would move the simulation */
        blink.next_status = (qu16)hal_now_ms(); /* told at once, as a stop on the brick's button is */
        return 0;
    }
    if (sscanf(line, "%u %u %u %u %u", &l, &r, &f, &b, &fresh) != 5) {
        fprintf(stderr, "brick_emu: bad simulator line '%s'\n", line);
        finish(2);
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

/* Reads what the link has, after waiting up to wait_ms for it (or, with
 * bytes left to write, for room). */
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
        p.events = (short)(POLLIN | (out_len ? POLLOUT : 0));
        poll(&p, 1, wait_ms);
        sync_clock(); /* what arrives is handled at the time it came */
    }
    n = read(link_fd, buf, sizeof buf);
    if (n > 0) {
        last_rx_us = now_us();
        rx_ended = 0;
        if (lnp)
            lnp_rx_feed(&lrx, buf, (qu16)n);
        else
            stream_rx_feed(&srx, buf, (qu16)n);
    } else if (!rx_ended && now_us() - last_rx_us > idle_us()) {
        rx_ended = 1; /* the host went quiet: what the parser holds ends here */
        if (lnp)
            lnp_rx_idle(&lrx);
        else
            stream_rx_idle(&srx);
    } else if (listen_fd >= 0 && (n == 0 || (errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR))) {
        drop_host(); /* the host hung up or reset: wait for the next */
    }
}

/* The simulator's end of the sensor pipe closed (its process ended, asked
 * or not): a brick that is not running never reads the pipe, and would
 * otherwise sit listening on its link for good. */
static int simulator_gone(void)
{
    struct pollfd p;
    p.fd = sim_in;
    p.events = POLLIN;
    p.revents = 0;
    return poll(&p, 1, 0) > 0 && (p.revents & (POLLHUP | POLLERR | POLLNVAL));
}

/* A step, when one is due, with the simulator's readings; else the link's
 * timers only. */
static void step_or_poll(void)
{
    static qu32 last;
    qu32 now = hal_now_ms();
    if (blink.running)
        stats.run_ms += (unsigned long)(now - last); /* the brick's clock while it runs */
    last = now;
    if (blink.running && (qs32)(now - app.next_ms) >= 0) {
        unsigned long late = (unsigned long)(now - app.next_ms);
        qu32 before = app.steps;
        if (!sim_step()) {
            brick_poll(&blink);
            return;
        }
        brick_poll(&blink);
        if (app.steps != before) {
            report_motors();
            if (!stats.steps++)
                stats.first_ms = now;
            stats.last_ms = now;
            if (late > stats.late_max_ms)
                stats.late_max_ms = late;
        }
    } else {
        brick_poll(&blink);
    }
}

/* Realtime: how long the loop may sleep: until the next step is due, the
 * transmitter may start the next frame, or 10 ms (the host window and the
 * heartbeat are far coarser). */
static int realtime_wait_ms(void)
{
    long long now = now_us(), wake = now + 10000;
    if (blink.running && t0_us + (long long)app.next_ms * 1000 < wake)
        wake = t0_us + (long long)app.next_ms * 1000; /* the brick's clock started at 0 */
    if (tx_pending() && !out_len) {
        long long free_at = tx_free_us > last_rx_us + quiet_us ? tx_free_us : last_rx_us + quiet_us;
        if (free_at > now) {
            if (free_at < wake)
                wake = free_at;
        } else if (!blink.tx_count && wake > now + 2000) {
            wake = now + 2000; /* unsolicited frames held for the host's window */
        }
    }
    return wake <= now ? 0 : (int)((wake - now + 999) / 1000);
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

static void usage(void)
{
    fprintf(stderr, "usage: brick_emu --sim-in FD --sim-out FD [--tcp PORT] [--node N] [--seed S] [--store FILE]\n"
                    "       [--lnp] [--realtime] [--air-baud B] [--air-bits N] [--quiet-ms Q] [--telemetry-every N]\n"
                    "       [--key HEX | --key-file FILE] [--pair-open]\n");
    exit(2);
}

/* 32 hex digits (whitespace around them allowed) into 16 bytes; 0 on success. */
static int parse_key(const char *hex, qu8 *key)
{
    int i;
    unsigned v;
    while (*hex == ' ' || *hex == '\n' || *hex == '\t')
        hex++;
    for (i = 0; i < MAC_KEY_BYTES; i++) {
        if (sscanf(hex + 2 * i, "%2x", &v) != 1 || !hex[2 * i + 1] || hex[2 * i] == ' ' || hex[2 * i + 1] == ' ')
            return -1;
        key[i] = (qu8)v;
    }
    hex += 2 * MAC_KEY_BYTES;
    while (*hex == ' ' || *hex == '\n' || *hex == '\r' || *hex == '\t')
        hex++;
    return *hex ? -1 : 0;
}

static int read_key_file(const char *path, qu8 *key)
{
    char buf[128];
    size_t n;
    FILE *f = fopen(path, "r");
    if (!f)
        return -1;
    n = fread(buf, 1, sizeof buf - 1, f);
    fclose(f);
    buf[n] = 0;
    return parse_key(buf, key);
}

/* The brick's display for pairing: a line on stdout, which the host's
 * Emulator reads (and `brickrl emulate` shows), the code in all its digits. */
typedef char pair_codes_have_six_digits[(PROTO_PAIR_CODES == 1000000L) ? 1 : -1];
static void show_code(qu32 code)
{
    if (code == PAIR_CODE_NONE)
        printf("pair-code none\n");
    else
        printf("pair-code %06lu\n", (unsigned long)code);
    fflush(stdout);
}

int main(int argc, char **argv)
{
    qc_params p;
    int i, tcp = -1, tele_every = -1;
    unsigned node = 1;
    unsigned long seed = 1;
    qu32 last_wall;
    qu8 key[MAC_KEY_BYTES];
    int have_key = 0, pair_open = 0;
    struct sigaction sa;
    for (i = 1; i < argc; i++) {
        const char *a = argv[i], *v = i + 1 < argc ? argv[i + 1] : 0;
        if (!strcmp(a, "--pair-open")) {
            pair_open = 1;
            continue;
        }
        if (!strcmp(a, "--realtime") || !strcmp(a, "--lnp")) {
            *(a[2] == 'r' ? &realtime : &lnp) = 1;
            continue;
        }
        if (!v)
            usage();
        i++;
        if (!strcmp(a, "--sim-in"))
            sim_in = atoi(v);
        else if (!strcmp(a, "--sim-out"))
            sim_out = atoi(v);
        else if (!strcmp(a, "--tcp"))
            tcp = atoi(v);
        else if (!strcmp(a, "--node"))
            node = (unsigned)atoi(v);
        else if (!strcmp(a, "--seed"))
            seed = strtoul(v, 0, 0);
        else if (!strcmp(a, "--store"))
            store_path = v;
        else if (!strcmp(a, "--air-baud"))
            air_baud = atol(v);
        else if (!strcmp(a, "--air-bits"))
            air_bits = atol(v);
        else if (!strcmp(a, "--quiet-ms"))
            quiet_us = (long long)(strtod(v, 0) * 1000);
        else if (!strcmp(a, "--telemetry-every"))
            tele_every = atoi(v);
        else if (!strcmp(a, "--key") || !strcmp(a, "--key-file")) {
            if ((a[5] ? read_key_file(v, key) : parse_key(v, key)) != 0) {
                fprintf(stderr, "brick_emu: %s %s: not a key of 32 hex digits\n", a, a[5] ? v : "(given)");
                exit(2);
            }
            have_key = 1;
        } else
            usage();
    }
    if (sim_in < 0 || sim_out < 0 || air_baud < 0 || air_bits <= 0 || tele_every > 255)
        usage();
    if (quiet_us < 0)
        quiet_us = air_baud ? 12LL * air_bits * 1000000 / air_baud : 0;
    /* SIGTERM ends the run with its stats; a reader gone is an error, not a signal */
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_term;
    sigaction(SIGTERM, &sa, 0); /* no SA_RESTART: a blocked read returns */
    sigaction(SIGINT, &sa, 0);
    signal(SIGPIPE, SIG_IGN);
    hal_init();
    load_store();
    tony_app_default_params(&p, (qu32)seed);
    tony_app_init(&app, &p, TONY_APP_TOLERANCE, TONY_APP_PERIOD_MS);
    brick_init(&blink, &app, (qu8)node, 64, 0);
    if (have_key && !blink.auth.paired)
        brick_pair(&blink, key);
    blink.entropy = host_entropy;
    blink.show_code = show_code;
    brick_pair_open(&blink, (qu8)pair_open);
    if (tele_every >= 0)
        blink.tele_every = (qu8)tele_every;
    stream_rx_init(&srx, to_brick, 0);
    lnp_rx_init(&lrx, to_brick, 0);
    if (tcp >= 0)
        open_tcp(tcp);
    else
        open_pty();
    fflush(stdout);
    t0_us = now_us();
    last_rx_us = t0_us - 1000000000LL; /* nothing heard yet */
    tx_free_us = t0_us;
    last_wall = wall_ms();
    for (;;) {
        if (stopping || (!blink.running && simulator_gone()))
            finish(0);
        sync_clock();
        service_link(0);
        if (!realtime) {
            qu32 now = wall_ms();
            int busy = isotp_tx_busy(&blink.tp) || blink.tp.rx_state || blink.tx_count > 2 || blink.unsol;
            if (blink.running && !busy) {
                /* simulated time: jump to the next step */
                if ((qs32)(hal_now_ms() - app.next_ms) < 0)
                    hal_mem_set_time(app.next_ms);
            } else {
                hal_mem_set_time(hal_now_ms() + (now - last_wall));
                if (blink.running) /* the simulation waits for the link */
                    app.next_ms += now - last_wall;
            }
            last_wall = now;
        }
        step_or_poll();
        save_store();
        transmit();
        if (realtime)
            service_link(realtime_wait_ms());
        else if (!blink.running || tx_pending() || out_len)
            service_link(1);
    }
}
