/* rlp_board_emulator: the board firmware core on Linux, behind a pseudo-terminal.
 *
 * The first stdout line is the pty slave path; open it like a USB serial port. The
 * emulator paces both directions at the configured baud rate (a pty has no wire speed of
 * its own) and models each servo as first-order motion toward its setpoint with a speed
 * limit. SIGINT or SIGTERM end it cleanly. */
#define _XOPEN_SOURCE 700
#define _DEFAULT_SOURCE

#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <poll.h>
#include <sys/stat.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <termios.h>
#include <time.h>
#include <unistd.h>

#include "rlp_board.h"

#define QUEUE_SIZE 8192

/* A byte queue drained at the line rate. */
typedef struct {
    uint8_t data[QUEUE_SIZE];
    size_t head, len;
    double credit;            /* bytes the line may carry now */
} queue;

typedef struct {
    float command[RLP_MAX_JOINTS];
    float pos[RLP_MAX_JOINTS];
    float vel[RLP_MAX_JOINTS];
    float tau_s, speed;       /* servo time constant and top speed */
    int laser;
    int verbose;
    uint32_t now_ms;          /* board clock, for the -v log */
    queue tx, rx;
} emulator;

static volatile sig_atomic_t stop_requested;

static void on_signal(int sig)
{
    (void)sig;
    stop_requested = 1;
}

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + ts.tv_nsec * 1e-9;
}

static void queue_push(queue *q, const uint8_t *bytes, size_t len)
{
    size_t i;
    for (i = 0; i < len && q->len < QUEUE_SIZE; i++) /* full: dropped, like a UART overrun */
        q->data[(q->head + q->len++) % QUEUE_SIZE] = bytes[i];
}

/* Takes up to `max` bytes the line has had time to carry. */
static size_t queue_take(queue *q, uint8_t *out, size_t max)
{
    size_t n = 0;
    while (n < max && q->len > 0 && q->credit >= 1.0) {
        out[n++] = q->data[q->head];
        q->head = (q->head + 1) % QUEUE_SIZE;
        q->len--;
        q->credit -= 1.0;
    }
    return n;
}

static void queue_add_credit(queue *q, double bytes, double cap)
{
    q->credit += bytes;
    if (q->credit > cap)
        q->credit = cap;     /* an idle line does not save up for a burst */
}

/* Board I/O callbacks. */
static void io_servo_write(void *ctx, uint8_t joint, float position)
{
    ((emulator *)ctx)->command[joint] = position;
}

static void io_laser_write(void *ctx, int on)
{
    emulator *e = ctx;
    if (e->verbose && e->laser != on)
        fprintf(stderr, "rlp_board_emulator: laser %s at %u ms\n", on ? "on" : "off",
                (unsigned)e->now_ms);
    e->laser = on;
}

static int io_read_joint(void *ctx, uint8_t joint, float *position, float *velocity)
{
    emulator *e = ctx;
    *position = e->pos[joint];
    *velocity = e->vel[joint];
    return 1;
}

static void io_send(void *ctx, const uint8_t *bytes, size_t len)
{
    queue_push(&((emulator *)ctx)->tx, bytes, len);
}

static void servo_step(emulator *e, unsigned joints, float dt)
{
    unsigned j;
    for (j = 0; j < joints; j++) {
        float v = (e->command[j] - e->pos[j]) / e->tau_s;
        if (v > e->speed)
            v = e->speed;
        if (v < -e->speed)
            v = -e->speed;
        e->pos[j] += v * dt;
        e->vel[j] = v;
    }
}

static int open_pty(char *slave_path, size_t size, int *slave_fd)
{
    struct termios tio;
    int master = posix_openpt(O_RDWR | O_NOCTTY);
    if (master < 0 || grantpt(master) != 0 || unlockpt(master) != 0) {
        perror("rlp_board_emulator: posix_openpt");
        return -1;
    }
    snprintf(slave_path, size, "%s", ptsname(master));
    /* Hold the slave open ourselves: the pty then survives hosts closing and reopening it,
     * and the line is raw (no echo, no newline translation) before anyone reads it. */
    *slave_fd = open(slave_path, O_RDWR | O_NOCTTY);
    if (*slave_fd < 0 || tcgetattr(*slave_fd, &tio) != 0) {
        perror("rlp_board_emulator: open slave");
        return -1;
    }
    cfmakeraw(&tio);
    tcsetattr(*slave_fd, TCSANOW, &tio);
    fcntl(master, F_SETFL, fcntl(master, F_GETFL) | O_NONBLOCK);
    return master;
}

/* --link may replace a symlink (a previous run's), never a file or directory. */
static int replaceable_link(const char *path)
{
    struct stat st;
    if (lstat(path, &st) != 0)
        return errno == ENOENT ? 1 : (perror("rlp_board_emulator: --link"), 0);
    if (S_ISLNK(st.st_mode))
        return 1;
    fprintf(stderr, "rlp_board_emulator: --link %s exists and is not a symlink; not replacing it\n", path);
    return 0;
}

static int points_to(const char *link, const char *target)
{
    char buf[256];
    ssize_t n = readlink(link, buf, sizeof buf - 1);
    if (n < 0)
        return 0;
    buf[n] = '\0';
    return strcmp(buf, target) == 0;
}

static void usage(void)
{
    fprintf(stderr,
            "usage: rlp_board_emulator [--link PATH] [--baud N] [--watchdog-ms N]\n"
            "                          [--telemetry-ms N] [--servo-tau-ms N] [--servo-speed RAD_S] [-v]\n"
            "  --link PATH   also make PATH a symlink to the pty (stable name across restarts)\n"
            "  --baud N      line rate to emulate, 0 = unpaced (default 115200)\n"
            "  -v            log every laser change (with the board time) on stderr\n");
}

static int parse_int(const char *s, long lo, long hi, long *out)
{
    char *end;
    long v = strtol(s, &end, 10);
    if (*s == '\0' || *end != '\0' || v < lo || v > hi)
        return -1;
    *out = v;
    return 0;
}

int main(int argc, char **argv)
{
    rlp_board_config cfg;
    rlp_board_io io;
    rlp_board board;
    emulator e;
    const char *link_path = NULL;
    char slave_path[128];
    long baud = 115200, v;
    int master, slave, i;
    double start, last, t;

    memset(&e, 0, sizeof e);
    rlp_board_default_config(&cfg);
    e.tau_s = 0.03f;
    e.speed = 6.0f;

    for (i = 1; i < argc; i++) {
        const char *a = argv[i];
        const char *val = i + 1 < argc ? argv[i + 1] : NULL;
        if (!strcmp(a, "-h") || !strcmp(a, "--help")) {
            usage();
            return 0;
        } else if (!strcmp(a, "-v")) {
            e.verbose = 1;
            continue;
        }
        if (!val) {
            fprintf(stderr, "rlp_board_emulator: %s needs a value\n", a);
            usage();
            return 2;
        }
        i++;
        if (!strcmp(a, "--link")) {
            link_path = val;
        } else if (!strcmp(a, "--baud") && parse_int(val, 0, 10000000, &baud) == 0) {
        } else if (!strcmp(a, "--watchdog-ms") && parse_int(val, 1, 60000, &v) == 0) {
            cfg.watchdog_ms = (uint16_t)v;
        } else if (!strcmp(a, "--telemetry-ms") && parse_int(val, 1, 60000, &v) == 0) {
            cfg.telemetry_period_ms = (uint16_t)v;
        } else if (!strcmp(a, "--servo-tau-ms") && parse_int(val, 1, 10000, &v) == 0) {
            e.tau_s = (float)v * 0.001f;
        } else if (!strcmp(a, "--servo-speed") && atof(val) > 0) {
            e.speed = (float)atof(val);
        } else {
            fprintf(stderr, "rlp_board_emulator: bad option or value: %s %s\n", a, val);
            usage();
            return 2;
        }
    }

    if (link_path && !replaceable_link(link_path))
        return 2;
    master = open_pty(slave_path, sizeof slave_path, &slave);
    if (master < 0)
        return 1;
    if (link_path) {
        unlink(link_path);
        if (symlink(slave_path, link_path) != 0) {
            fprintf(stderr, "rlp_board_emulator: cannot link %s: %s\n", link_path, strerror(errno));
            return 1;
        }
    }

    signal(SIGINT, on_signal);
    signal(SIGTERM, on_signal);
    signal(SIGPIPE, SIG_IGN);

    printf("%s\n", slave_path);
    fflush(stdout);

    io.ctx = &e;
    io.servo_write = io_servo_write;
    io.laser_write = io_laser_write;
    io.read_joint = io_read_joint;
    io.send = io_send;
    start = last = now_s();
    rlp_board_init(&board, &cfg, &io, 0);

    while (!stop_requested) {
        uint8_t buf[512];
        struct pollfd pfd;
        ssize_t n;
        size_t k;
        double line_bytes;
        uint32_t ms;

        pfd.fd = master;
        pfd.events = POLLIN;
        poll(&pfd, 1, 1);

        t = now_s();
        ms = (uint32_t)(uint64_t)((t - start) * 1000.0);   /* wraps as a board's millis() does */
        e.now_ms = ms;
        /* 10 bits per byte on an 8N1 line. */
        line_bytes = baud > 0 ? (t - last) * (double)baud / 10.0 : 1e9;
        queue_add_credit(&e.rx, line_bytes, baud > 0 ? baud / 10.0 * 0.002 + 1 : 1e9);
        queue_add_credit(&e.tx, line_bytes, baud > 0 ? baud / 10.0 * 0.002 + 1 : 1e9);

        n = read(master, buf, sizeof buf);
        if (n > 0)
            queue_push(&e.rx, buf, (size_t)n);

        k = queue_take(&e.rx, buf, sizeof buf);
        if (k)
            rlp_board_receive(&board, buf, k, ms);

        servo_step(&e, cfg.joint_count, (float)(t - last));
        rlp_board_tick(&board, ms);
        last = t;

        k = queue_take(&e.tx, buf, sizeof buf);
        if (k && write(master, buf, k) < 0 && errno != EAGAIN && errno != EIO)
            break;       /* nobody reading is fine (EAGAIN); anything else ends us */
    }

    if (link_path && points_to(link_path, slave_path))   /* ours still: not a successor's */
        unlink(link_path);
    close(slave);
    close(master);
    return 0;
}
