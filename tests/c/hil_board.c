/*
 * hil_board.c: the board side of the Subjugator HIL wire protocol, version 2,
 * written from docs/hil_protocol.md, with a PD law.
 *
 * It proves the protocol outside Python: tests/system/test_hil.py compiles it
 * with the system's C compiler and closes the loop through the proxy FMU.
 * It answers the newest request only: after a blocking read it reads, without
 * waiting, every request already queued and keeps the newest one per sender
 * (docs/hil_protocol.md, "Answer the newest").
 *
 *   cc -std=c99 -O2 -Wall -Wextra -o hil_board hil_board.c -lm
 *   ./hil_board [PORT]     (PORT 0 or absent: any free port; the port is printed)
 *
 * Frames are decoded byte by byte as little-endian, so the program is correct
 * on any host byte order; doubles are assumed to be IEEE-754 binary64.
 */
#define _POSIX_C_SOURCE 200112L
#include <arpa/inet.h>
#include <errno.h>
#include <math.h>
#include <netinet/in.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>

#define MAGIC 0x4C484A53u /* bytes 'S' 'J' 'H' 'L' */
#define VERSION 2u
#define TYPE_REQUEST 1u
#define TYPE_REPLY 2u
#define HEADER_SIZE 24
#define REQUEST_COUNT 30
#define REPLY_COUNT 12
#define REQUEST_SIZE (HEADER_SIZE + 8 * REQUEST_COUNT) /* 264 */
#define REPLY_SIZE (HEADER_SIZE + 8 * REPLY_COUNT)     /* 120 */

/* Request value indices (docs/hil_protocol.md, section "Values"). */
enum { X_D = 0, RATE_D = 6, STATE = 18 };
enum { U = 0, V, W, P, Q, R, X, Y, Z, ROLL, PITCH, YAW };

/* Vehicle geometry of eq 14 (paper IV.A: 53.37 in long, 29.1 in wide) and the
 * motor limit (paper IV.B: 107 N). */
static const double LENGTH = 53.37 * 0.0254; /* m */
static const double WIDTH = 29.1 * 0.0254;   /* m */
static const double THRUST_MAX = 107.0;      /* N */

/* PD gains in the body frame, chosen for this test board: a closed-loop
 * natural frequency near 1 rad/s on the nominal mass (~130 kg with added
 * mass) and inertias (~30 kg m^2), damped near critically. */
static const double KP_LINEAR = 150.0;  /* N/m */
static const double KD_LINEAR = 300.0;  /* N s/m */
static const double KP_ANGULAR = 40.0;  /* N m/rad */
static const double KD_ANGULAR = 60.0;  /* N m s/rad */

static uint32_t get_u32(const unsigned char *b) {
    return (uint32_t)b[0] | (uint32_t)b[1] << 8 | (uint32_t)b[2] << 16 | (uint32_t)b[3] << 24;
}
static uint16_t get_u16(const unsigned char *b) { return (uint16_t)(b[0] | b[1] << 8); }
static uint64_t get_u64(const unsigned char *b) {
    uint64_t v = 0;
    for (int i = 7; i >= 0; --i) v = v << 8 | b[i];
    return v;
}
static double get_f64(const unsigned char *b) {
    uint64_t bits = 0;
    double value;
    for (int i = 7; i >= 0; --i) bits = bits << 8 | b[i];
    memcpy(&value, &bits, sizeof value);
    return value;
}
static void put_u32(unsigned char *b, uint32_t v) {
    for (int i = 0; i < 4; ++i) b[i] = (unsigned char)(v >> (8 * i));
}
static void put_u16(unsigned char *b, uint16_t v) {
    b[0] = (unsigned char)v;
    b[1] = (unsigned char)(v >> 8);
}
static void put_f64(unsigned char *b, double value) {
    uint64_t bits;
    memcpy(&bits, &value, sizeof bits);
    for (int i = 0; i < 8; ++i) b[i] = (unsigned char)(bits >> (8 * i));
}

static double wrap(double angle) { return atan2(sin(angle), cos(angle)); }
static double clip(double f) { return f > THRUST_MAX ? THRUST_MAX : (f < -THRUST_MAX ? -THRUST_MAX : f); }

/* PD law: pose error rotated into the body frame (R^T of eq 4), velocity
 * error against the desired velocity in the body frame; forces by B^-1 of
 * eq 14; outputs f (N) and s = velocity error + pose error (m/s, rad/s). */
static void pd_law(const double *in, double *out) {
    const double *st = in + STATE;
    double cr = cos(st[ROLL]), sr = sin(st[ROLL]), cp = cos(st[PITCH]), sp = sin(st[PITCH]);
    double cy = cos(st[YAW]), sy = sin(st[YAW]);
    /* R (body to NED), z-y-x Euler angles, eq 4 */
    double rot[3][3] = {{cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr},
                        {sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr},
                        {-sp, cp * sr, cp * cr}};
    double e_world[3], v_world[3], e_body[3], v_body[3], tau[6], s[6];
    for (int i = 0; i < 3; ++i) {
        e_world[i] = in[X_D + i] - st[X + i];
        v_world[i] = in[RATE_D + i];
    }
    for (int i = 0; i < 3; ++i) {
        e_body[i] = rot[0][i] * e_world[0] + rot[1][i] * e_world[1] + rot[2][i] * e_world[2];
        v_body[i] = rot[0][i] * v_world[0] + rot[1][i] * v_world[1] + rot[2][i] * v_world[2];
        double ve = v_body[i] - st[U + i];
        tau[i] = KP_LINEAR * e_body[i] + KD_LINEAR * ve;
        s[i] = -(ve + e_body[i]);
    }
    for (int i = 0; i < 3; ++i) { /* small angles: Euler-angle errors and rates taken as body-axis ones */
        double e = wrap(in[X_D + 3 + i] - st[ROLL + i]);
        double ve = in[RATE_D + 3 + i] - st[P + i];
        tau[3 + i] = KP_ANGULAR * e + KD_ANGULAR * ve;
        s[3 + i] = -(ve + e);
    }
    /* B^-1 of eq 14 (forces ordered xL xR yT yB zF zB as in eq 15). */
    out[0] = clip(tau[0] / 2 + tau[5] / WIDTH);
    out[1] = clip(tau[0] / 2 - tau[5] / WIDTH);
    out[2] = clip(tau[1] / 2 + tau[3] / WIDTH);
    out[3] = clip(tau[1] / 2 - tau[3] / WIDTH);
    out[4] = clip(-tau[2] / 2 + tau[4] / LENGTH);
    out[5] = clip(-tau[2] / 2 - tau[4] / LENGTH);
    for (int i = 0; i < 6; ++i) out[6 + i] = s[i];
}

/* 0 if the datagram is a valid request, else a short reason (docs: "Checks"). */
static const char *check_request(const unsigned char *b, long length) {
    if (length != REQUEST_SIZE) return "length";
    if (get_u32(b) != MAGIC) return "magic";
    if (b[4] != VERSION) return "version";
    if (b[5] != TYPE_REQUEST) return "type";
    if (get_u16(b + 6) != REQUEST_COUNT) return "count";
    for (int i = 0; i <= REQUEST_COUNT; ++i) /* time and values */
        if (!isfinite(get_f64(b + 16 + 8 * i))) return "not finite";
    return 0;
}

/* A request as received: its bytes, length and sender. */
struct request {
    unsigned char bytes[REQUEST_SIZE + 1];
    long length;
    struct sockaddr_in sender;
    socklen_t sender_size;
};

/* Read one datagram (flags 0: wait; MSG_DONTWAIT: only if one is queued); 1 if a valid
 * request was read, 0 if an invalid one (reported), -1 if none was waiting. */
static int receive(int fd, struct request *r, int flags) {
    r->sender_size = sizeof r->sender;
    r->length = (long)recvfrom(fd, r->bytes, sizeof r->bytes, flags, (struct sockaddr *)&r->sender,
                               &r->sender_size);
    if (r->length < 0) return (errno == EAGAIN || errno == EWOULDBLOCK) ? -1 : 0;
    const char *fault = check_request(r->bytes, r->length);
    if (fault) {
        fprintf(stderr, "hil_board: rejected a datagram of %ld bytes: %s\n", r->length, fault);
        return 0;
    }
    return 1;
}

static int same_sender(const struct request *a, const struct request *b) {
    return a->sender.sin_addr.s_addr == b->sender.sin_addr.s_addr && a->sender.sin_port == b->sender.sin_port;
}

static void answer(int fd, const struct request *r) {
    unsigned char out[REPLY_SIZE];
    double values[REQUEST_COUNT], reply[REPLY_COUNT];
    for (int i = 0; i < REQUEST_COUNT; ++i) values[i] = get_f64(r->bytes + HEADER_SIZE + 8 * i);
    pd_law(values, reply);
    put_u32(out, MAGIC);
    out[4] = VERSION;
    out[5] = TYPE_REPLY;
    put_u16(out + 6, REPLY_COUNT);
    memcpy(out + 8, r->bytes + 8, 8);   /* sequence number (uint64), echoed */
    memcpy(out + 16, r->bytes + 16, 8); /* simulation time, echoed bit for bit */
    for (int i = 0; i < REPLY_COUNT; ++i) put_f64(out + HEADER_SIZE + 8 * i, reply[i]);
    sendto(fd, out, sizeof out, 0, (const struct sockaddr *)&r->sender, r->sender_size);
}

int main(int argc, char **argv) {
    int port = argc > 1 ? atoi(argv[1]) : 0;
    int fd = socket(AF_INET, SOCK_DGRAM, 0);
    struct sockaddr_in address;
    socklen_t size = sizeof address;
    memset(&address, 0, sizeof address);
    address.sin_family = AF_INET;
    address.sin_port = htons((uint16_t)port);
    address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    if (fd < 0 || bind(fd, (struct sockaddr *)&address, sizeof address) != 0 ||
        getsockname(fd, (struct sockaddr *)&address, &size) != 0) {
        perror("hil_board: socket");
        return 1;
    }
    printf("hil_board: listening on udp://127.0.0.1:%u\n", (unsigned)ntohs(address.sin_port));
    fflush(stdout);
    static struct request slots[2];
    struct request *held = &slots[0], *next = &slots[1];
    for (;;) {
        if (receive(fd, held, 0) != 1) continue;
        /* Answer the newest: drain what is queued, keep the greatest sequence per sender. */
        for (int got; (got = receive(fd, next, MSG_DONTWAIT)) != -1;) {
            if (got != 1) continue;
            if (!same_sender(held, next))
                answer(fd, held); /* another simulation: answer the one held, hold this one */
            else if (get_u64(next->bytes + 8) < get_u64(held->bytes + 8))
                continue;         /* older than the one held: skipped */
            struct request *swap = held;
            held = next;
            next = swap;
        }
        answer(fd, held);
    }
}
