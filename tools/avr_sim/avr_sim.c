/*
 * miura_avr_sim: an Arduino Mega 2560 board in simavr (libsimavr), for `miura sim --target avr`
 * and `miura flash --board megaatmega2560`.
 *
 *   miura_avr_sim --board-file FILE --bootloader HEX [--image HEX] [--bus HOST:PORT] [--clock FILE]
 *
 * - The ATmega2560 at 16 MHz boots at the boot section (0x3E000, as with the BOOTRST fuse), where
 *   the stk500v2 bootloader hex is kept; avrdude (-c wiring) speaks to that bootloader, which
 *   writes the flash by self-programming, byte for byte as on a board.
 * - FILE holds the flash (256 KiB) then the EEPROM (4 KiB), kept across runs: read at start,
 *   written (atomically) at exit, at every reset and whenever it changed in the last second.
 *   A new file is an erased chip with the bootloader; --image HEX programs an application into it
 *   as an ISP programmer would (only used when the flash holds none).
 * - UART0 is a pseudo-terminal; the first stdout line is `port: /dev/pts/N`, the second
 *   `app: running` once the MCU first runs the application (left the bootloader): until then a
 *   byte on the port keeps the stk500v2 bootloader waiting for a programmer. The bridge is this
 *   program's own: bytes from the pty wait here and go into the UART only while it signals XON
 *   (simavr's input FIFO has room), polled from the simulation loop, so none are lost or stuck.
 * - Reset without DTR (a pty has none): setting the pty to 1200 baud resets the MCU into its
 *   bootloader, the "1200 bps touch" that PlatformIO and the Arduino tools use for boards whose
 *   USB port has no DTR line. The touch is the change to 1200: set it, wait 0.1 s, set the
 *   speed back before closing (avrdude restores the speed it found when it closes, so a port
 *   left at 1200 would reset the board again after the upload). SIGUSR1 prints the statistics line to stderr.
 * - UART1 is the servo bus: a TCP connection to the host's servo simulator (the same bus server
 *   that miura_sil and the QEMU board use). The transceiver's direction pin (digital 2 = PE4,
 *   MIURA_BUS_DIR_PIN) is observed: a byte sent while it is low (receiving) is counted as a
 *   direction error, and a byte arriving while it is high (the transceiver's receiver is off)
 *   is held until it is low again and counted.
 * - Simulated time never runs ahead of the wall clock, and may fall behind it (simavr on a busy
 *   machine runs at a fraction of 16 MHz): --clock FILE publishes it, as int64 nanoseconds since
 *   start (host byte order, at offset 0, updated every few hundred simulated microseconds), so
 *   that the host's servos and plant, and its clients' deadlines, run on the board's time.
 * - SRAM is filled with a pattern at every reset; the statistics line gives the static RAM (up
 *   to the first untouched run), the peak stack (RAMEND down to the deepest byte written above
 *   the static RAM) and the bytes never written since the reset.
 */
#define _GNU_SOURCE
#include <errno.h>
#include <fcntl.h>
#include <netdb.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <signal.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <sys/socket.h>
#include <termios.h>
#include <time.h>
#include <unistd.h>

#include <simavr/avr_eeprom.h>
#include <simavr/avr_ioport.h>
#include <simavr/avr_uart.h>
#include <simavr/sim_avr.h>

#define FREQ_HZ 16000000u
#define FLASH_SIZE (256u * 1024u)
#define EEPROM_SIZE 4096u
#define BOOT_BASE 0x3E000u
#define RAM_START 0x200u
#define STACK_PATTERN 0xA5u
#define UNTOUCHED_RUN 16   /* pattern bytes in a row that end the stack */
#define SLICE 4000         /* instructions between two looks at the file descriptors */
#define BUF_CAP 65536u
#define SAVE_EVERY_NS 1000000000LL

typedef struct {
    uint8_t data[BUF_CAP];
    size_t head, len;
} Fifo;

static int fifo_put(Fifo *f, uint8_t b) {
    if (f->len == BUF_CAP) return 0;
    f->data[(f->head + f->len) % BUF_CAP] = b;
    f->len++;
    return 1;
}

static uint8_t fifo_get(Fifo *f) {
    uint8_t b = f->data[f->head];
    f->head = (f->head + 1) % BUF_CAP;
    f->len--;
    return b;
}

typedef struct {
    avr_irq_t *input;
    int xoff;    /* the UART's input FIFO is full: hold bytes here */
    Fifo rx, tx; /* rx: to the UART; tx: from the UART, to the peer */
    unsigned long dropped;
} Uart;

static avr_t *g_avr;
static Uart g_u0, g_u1;
static int g_dir_high;
static unsigned long g_dir_errors, g_rx_while_tx, g_resets;
static volatile sig_atomic_t g_stop, g_stats_asked;
/* The deepest point of the stack since the last reset: where the program was (pc, a byte
   address) and the stack as it stood, to name the call chain that needs the most
   (MIURA_AVR_STACK_DUMP=FILE writes it at exit: RAMEND - sp bytes from sp + 1 up). */
static uint16_t g_min_sp;
static uint32_t g_min_sp_pc;
static uint8_t g_deep_stack[8192];
static uint8_t g_saved[FLASH_SIZE + EEPROM_SIZE];

static int64_t now_ns(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (int64_t)ts.tv_sec * 1000000000LL + ts.tv_nsec;
}

static void on_xoff(struct avr_irq_t *irq, uint32_t value, void *param) {
    (void)irq;
    ((Uart *)param)->xoff = value != 0;
}

static void on_xon(struct avr_irq_t *irq, uint32_t value, void *param) {
    (void)irq;
    if (value) ((Uart *)param)->xoff = 0;
}

static void on_output(struct avr_irq_t *irq, uint32_t value, void *param) {
    Uart *u = (Uart *)param;
    (void)irq;
    if (u == &g_u1 && !g_dir_high) g_dir_errors++;
    if (!fifo_put(&u->tx, (uint8_t)value)) u->dropped++;
}

static void on_dir(struct avr_irq_t *irq, uint32_t value, void *param) {
    (void)irq;
    (void)param;
    g_dir_high = value != 0;
}

static void uart_attach(Uart *u, char name) {
    uint32_t flags = 0;
    /* No console echo of the UART's bytes, and no usleep when firmware polls the status
       register (the bootloader polls; the loop below keeps time). */
    avr_ioctl(g_avr, AVR_IOCTL_UART_GET_FLAGS(name), &flags);
    flags &= ~(uint32_t)(AVR_UART_FLAG_STDIO | AVR_UART_FLAG_POLL_SLEEP);
    avr_ioctl(g_avr, AVR_IOCTL_UART_SET_FLAGS(name), &flags);
    u->input = avr_io_getirq(g_avr, AVR_IOCTL_UART_GETIRQ(name), UART_IRQ_INPUT);
    avr_irq_register_notify(avr_io_getirq(g_avr, AVR_IOCTL_UART_GETIRQ(name), UART_IRQ_OUTPUT), on_output, u);
    avr_irq_register_notify(avr_io_getirq(g_avr, AVR_IOCTL_UART_GETIRQ(name), UART_IRQ_OUT_XOFF), on_xoff, u);
    avr_irq_register_notify(avr_io_getirq(g_avr, AVR_IOCTL_UART_GETIRQ(name), UART_IRQ_OUT_XON), on_xon, u);
}

/* Bytes waiting here go into the UART while its FIFO has room (XOFF is raised as it fills). */
static void uart_feed(Uart *u, int hold) {
    while (u->rx.len && !u->xoff && !hold) avr_raise_irq(u->input, fifo_get(&u->rx));
}

static void no_sleep(avr_t *avr, avr_cycle_count_t how_long) {
    (void)avr;
    (void)how_long; /* simulated sleep costs no wall time; the main loop keeps the pace */
}

/* ---- Intel HEX (record types 00, 01, 02, 04), into a flash image ---- */
static int hex_nibble(char c) {
    if (c >= '0' && c <= '9') return c - '0';
    if (c >= 'A' && c <= 'F') return c - 'A' + 10;
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    return -1;
}

static int load_hex(const char *path, uint8_t *flash, uint32_t *lowest, uint32_t *highest) {
    FILE *f = fopen(path, "r");
    char line[600];
    uint32_t base = 0;
    int ok = 0, lineno = 0;
    if (!f) {
        fprintf(stderr, "avr_sim: cannot open %s: %s\n", path, strerror(errno));
        return 0;
    }
    *lowest = UINT32_MAX;
    *highest = 0;
    while (fgets(line, sizeof line, f)) {
        uint8_t rec[300];
        size_t n = 0, i;
        unsigned sum = 0;
        ++lineno;
        if (line[0] != ':') continue;
        for (i = 1; hex_nibble(line[i]) >= 0 && hex_nibble(line[i + 1]) >= 0 && n < sizeof rec; i += 2)
            rec[n++] = (uint8_t)(hex_nibble(line[i]) << 4 | hex_nibble(line[i + 1]));
        for (i = 0; i < n; ++i) sum += rec[i];
        if (n < 5 || n != (size_t)rec[0] + 5u || (sum & 0xFF) != 0) {
            fprintf(stderr, "avr_sim: %s:%d: bad record\n", path, lineno);
            break;
        }
        uint32_t addr = base + ((uint32_t)rec[1] << 8 | rec[2]);
        if (rec[3] == 0) {
            if (addr + rec[0] > FLASH_SIZE) {
                fprintf(stderr, "avr_sim: %s:%d: beyond the flash\n", path, lineno);
                break;
            }
            memcpy(flash + addr, rec + 4, rec[0]);
            if (addr < *lowest) *lowest = addr;
            if (addr + rec[0] > *highest) *highest = addr + rec[0];
        } else if (rec[3] == 1) {
            ok = 1;
            break;
        } else if (rec[3] == 2 && rec[0] == 2) {
            base = ((uint32_t)rec[4] << 8 | rec[5]) << 4;
        } else if (rec[3] == 4 && rec[0] == 2) {
            base = ((uint32_t)rec[4] << 8 | rec[5]) << 16;
        }
    }
    fclose(f);
    if (!ok) fprintf(stderr, "avr_sim: %s: no end record\n", path);
    return ok;
}

/* ---- The board file: flash, then EEPROM ---- */
static void eeprom_io(uint8_t *buf, int set) {
    avr_eeprom_desc_t d = {.ee = buf, .offset = 0, .size = EEPROM_SIZE};
    avr_ioctl(g_avr, set ? AVR_IOCTL_EEPROM_SET : AVR_IOCTL_EEPROM_GET, &d);
    if (!set) memcpy(buf, d.ee, EEPROM_SIZE); /* GET points d.ee at the EEPROM itself */
}

static int board_load(const char *path) {
    static uint8_t img[FLASH_SIZE + EEPROM_SIZE];
    FILE *f = fopen(path, "rb");
    if (!f) return 0;
    size_t n = fread(img, 1, sizeof img, f);
    fclose(f);
    if (n != sizeof img) {
        fprintf(stderr, "avr_sim: %s is %zu bytes, not a board file (%zu); starting erased\n", path, n, sizeof img);
        return 0;
    }
    memcpy(g_avr->flash, img, FLASH_SIZE);
    eeprom_io(img + FLASH_SIZE, 1);
    memcpy(g_saved, img, sizeof img);
    return 1;
}

static void board_save(const char *path) {
    static uint8_t img[FLASH_SIZE + EEPROM_SIZE];
    char tmp[4096];
    memcpy(img, g_avr->flash, FLASH_SIZE);
    eeprom_io(img + FLASH_SIZE, 0);
    if (memcmp(img, g_saved, sizeof img) == 0) return;
    snprintf(tmp, sizeof tmp, "%s.tmp", path);
    FILE *f = fopen(tmp, "wb");
    if (!f || fwrite(img, 1, sizeof img, f) != sizeof img || fclose(f) != 0 || rename(tmp, path) != 0) {
        fprintf(stderr, "avr_sim: cannot write %s: %s\n", path, strerror(errno));
        return;
    }
    memcpy(g_saved, img, sizeof img);
}

/* ---- Stack and RAM use since the last reset ---- */
static void ram_fill(void) {
    memset(g_avr->data + RAM_START, STACK_PATTERN, (size_t)g_avr->ramend + 1 - RAM_START);
}

/* The start-up code writes all of .data and .bss, and the image allocates nothing on a heap:
   the first run of untouched bytes above RAMSTART is the end of the static data, and the
   lowest written byte above it is the deepest the stack went (frames may hold untouched holes,
   so the stack is measured from below, not from RAMEND down). */
static void stats_print(const char *why) {
    int top = g_avr->ramend, gap = top + 1, lo = top + 1, run = 0;
    unsigned untouched = 0;
    for (int a = RAM_START; a <= top; ++a) {
        run = g_avr->data[a] == STACK_PATTERN ? run + 1 : 0;
        if (run == UNTOUCHED_RUN) {
            gap = a + 1 - UNTOUCHED_RUN;
            break;
        }
    }
    for (int a = gap; a <= top; ++a) {
        if (g_avr->data[a] != STACK_PATTERN) {
            lo = a;
            break;
        }
    }
    for (int a = RAM_START; a <= top; ++a) untouched += g_avr->data[a] == STACK_PATTERN;
    fprintf(stderr,
            "avr_sim: %s: peak_stack %d B, untouched_ram %u of %d B, static_ram %d B, resets %lu, bus_dir_errors %lu, "
            "bus_rx_while_tx %lu, dropped %lu/%lu, cycles %llu, deepest_pc %#x\n",
            why, top + 1 - lo, untouched, top + 1 - (int)RAM_START, gap - (int)RAM_START, g_resets, g_dir_errors,
            g_rx_while_tx,
            g_u0.dropped, g_u1.dropped, (unsigned long long)g_avr->cycle, g_min_sp_pc);
}

static uint16_t sp_now(void) { return (uint16_t)(g_avr->data[R_SPL] | g_avr->data[R_SPH] << 8); }

static void note_sp(void) {
    uint16_t sp = sp_now();
    if (sp >= g_min_sp || sp < RAM_START) return;
    g_min_sp = sp;
    g_min_sp_pc = g_avr->pc;
    memcpy(g_deep_stack, g_avr->data + sp + 1, (size_t)(g_avr->ramend - sp));
}

static void stack_dump(void) {
    const char *path = getenv("MIURA_AVR_STACK_DUMP");
    if (!path || g_min_sp == UINT16_MAX) return;
    FILE *f = fopen(path, "wb");
    if (!f) return;
    fprintf(f, "sp %#x pc %#x ramend %#x\n", g_min_sp, g_min_sp_pc, g_avr->ramend);
    fwrite(g_deep_stack, 1, (size_t)(g_avr->ramend - g_min_sp), f);
    fclose(f);
}

static void mcu_reset(void) {
    avr_reset(g_avr);
    g_avr->pc = BOOT_BASE;
    g_min_sp = UINT16_MAX;
    ram_fill();
    g_resets++;
}

/* ---- I/O ---- */
static int open_pty(int *slave) {
    int m = posix_openpt(O_RDWR | O_NOCTTY | O_NONBLOCK);
    struct termios t;
    if (m < 0 || grantpt(m) || unlockpt(m)) return -1;
    /* Held open so the master never sees a hang-up between clients; raw, so nothing echoes. */
    *slave = open(ptsname(m), O_RDWR | O_NOCTTY);
    if (*slave < 0 || tcgetattr(*slave, &t)) return -1;
    cfmakeraw(&t);
    cfsetspeed(&t, B115200);
    tcsetattr(*slave, TCSANOW, &t);
    return m;
}

static int connect_bus(const char *spec) {
    char host[256];
    const char *colon = strrchr(spec, ':');
    struct addrinfo hints = {.ai_family = AF_INET, .ai_socktype = SOCK_STREAM}, *ai;
    int one = 1, s;
    if (!colon || (size_t)(colon - spec) >= sizeof host) return -1;
    memcpy(host, spec, (size_t)(colon - spec));
    host[colon - spec] = 0;
    if (getaddrinfo(host, colon + 1, &hints, &ai)) return -1;
    s = socket(AF_INET, SOCK_STREAM, 0);
    if (s < 0 || connect(s, ai->ai_addr, ai->ai_addrlen)) {
        freeaddrinfo(ai);
        return -1;
    }
    freeaddrinfo(ai);
    setsockopt(s, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
    fcntl(s, F_SETFL, O_NONBLOCK);
    return s;
}

/* Moves bytes between a descriptor and a UART's two queues; returns 0 when the peer is gone. */
static int pump(int fd, Uart *u, int is_socket) {
    uint8_t buf[4096];
    size_t room = BUF_CAP - u->rx.len;
    ssize_t n = read(fd, buf, room < sizeof buf ? room : sizeof buf);
    if (n > 0) {
        if (u == &g_u1 && g_dir_high) g_rx_while_tx += (unsigned long)n; /* receiver off on a board */
        for (ssize_t i = 0; i < n; ++i) fifo_put(&u->rx, buf[i]);
    } else if (n == 0 && is_socket) {
        return 0;
    }
    while (u->tx.len) {
        size_t chunk = u->tx.len, first = BUF_CAP - u->tx.head;
        if (chunk > first) chunk = first;
        ssize_t w = write(fd, u->tx.data + u->tx.head, chunk);
        if (w <= 0) {
            /* Nobody reads the pty: what the board says meanwhile is lost, as on a wire. */
            if (!is_socket && (errno == EAGAIN || errno == EIO)) {
                u->dropped += u->tx.len;
                u->tx.head = (u->tx.head + u->tx.len) % BUF_CAP;
                u->tx.len = 0;
            }
            break;
        }
        u->tx.head = (u->tx.head + (size_t)w) % BUF_CAP;
        u->tx.len -= (size_t)w;
    }
    return 1;
}

static void on_signal(int sig) {
    if (sig == SIGUSR1)
        g_stats_asked = 1;
    else
        g_stop = 1;
}

static void usage(void) {
    fprintf(stderr, "usage: miura_avr_sim --board-file FILE --bootloader HEX [--image HEX] [--bus HOST:PORT] [--clock FILE]\n");
}

/* The published simulated time (--clock): one int64 in a shared mapping of FILE. */
static int64_t *open_clock(const char *path) {
    int fd = open(path, O_RDWR | O_CREAT | O_TRUNC, 0644);
    if (fd < 0 || ftruncate(fd, sizeof(int64_t)) != 0) return NULL;
    void *p = mmap(NULL, sizeof(int64_t), PROT_READ | PROT_WRITE, MAP_SHARED, fd, 0);
    close(fd);
    return p == MAP_FAILED ? NULL : (int64_t *)p;
}

int main(int argc, char **argv) {
    const char *board = NULL, *boot = NULL, *image = NULL, *bus = NULL, *clock_path = NULL;
    for (int i = 1; i < argc; ++i) {
        const char *v = i + 1 < argc ? argv[i + 1] : NULL;
        if (!v) { usage(); return 2; }
        if (!strcmp(argv[i], "--board-file")) board = v;
        else if (!strcmp(argv[i], "--bootloader")) boot = v;
        else if (!strcmp(argv[i], "--image")) image = v;
        else if (!strcmp(argv[i], "--bus")) bus = v;
        else if (!strcmp(argv[i], "--clock")) clock_path = v;
        else { usage(); return 2; }
        ++i;
    }
    if (!board || !boot) { usage(); return 2; }

    g_avr = avr_make_mcu_by_name("atmega2560");
    if (!g_avr) { fprintf(stderr, "avr_sim: simavr has no atmega2560 core\n"); return 1; }
    avr_init(g_avr);
    g_avr->frequency = FREQ_HZ;
    g_avr->sleep = no_sleep;
    g_avr->log = 0;
    if (g_avr->flashend + 1 != FLASH_SIZE || g_avr->e2end + 1 != EEPROM_SIZE) {
        fprintf(stderr, "avr_sim: unexpected atmega2560 memory sizes\n");
        return 1;
    }

    uint32_t lo, hi;
    if (!board_load(board)) {
        memset(g_avr->flash, 0xFF, FLASH_SIZE); /* an erased chip */
        uint8_t ee[EEPROM_SIZE];
        memset(ee, 0xFF, sizeof ee);
        eeprom_io(ee, 1);
    }
    /* The boot section is lock-bit protected on a board: always the bootloader of the file. */
    if (!load_hex(boot, g_avr->flash, &lo, &hi)) return 1;
    if (lo < BOOT_BASE) { fprintf(stderr, "avr_sim: %s starts at %#x, below the boot section\n", boot, lo); return 1; }
    if (image && g_avr->flash[0] == 0xFF && g_avr->flash[1] == 0xFF) {
        if (!load_hex(image, g_avr->flash, &lo, &hi)) return 1;
        if (hi > BOOT_BASE) { fprintf(stderr, "avr_sim: %s reaches into the boot section\n", image); return 1; }
    }
    g_avr->reset_pc = BOOT_BASE;
    g_avr->codeend = FLASH_SIZE - 1;

    uart_attach(&g_u0, '0');
    uart_attach(&g_u1, '1');
    avr_irq_register_notify(avr_io_getirq(g_avr, AVR_IOCTL_IOPORT_GETIRQ('E'), 4), on_dir, NULL);

    int slave = -1, master = open_pty(&slave);
    if (master < 0) { fprintf(stderr, "avr_sim: no pty: %s\n", strerror(errno)); return 1; }
    int64_t *clock_out = NULL;
    if (clock_path && !(clock_out = open_clock(clock_path))) {
        fprintf(stderr, "avr_sim: cannot map the clock file %s: %s\n", clock_path, strerror(errno));
        return 1;
    }
    int bus_fd = -1;
    if (bus && (bus_fd = connect_bus(bus)) < 0) {
        fprintf(stderr, "avr_sim: cannot connect the servo bus to %s: %s\n", bus, strerror(errno));
        return 1;
    }

    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal;
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGTERM, &sa, NULL);
    sigaction(SIGUSR1, &sa, NULL);
    signal(SIGPIPE, SIG_IGN);

    mcu_reset();
    g_resets = 0;
    printf("port: %s\n", ptsname(master));
    fflush(stdout);

    int64_t t0 = now_ns(), last_save = t0;
    /* Simulated time, counted in cycles across resets (a reset may restart the core's count). */
    avr_cycle_count_t last_cycle = g_avr->cycle, sim_cycles = 0;
    speed_t speed = B115200;
    int app_seen = 0;
    while (!g_stop) {
        for (int i = 0; i < SLICE; ++i) {
            int st = avr_run(g_avr);
            note_sp();
            if (st == cpu_Done || st == cpu_Crashed) {
                /* A crashed core (e.g. a jump into nowhere) restarts as the reset pin would. */
                fprintf(stderr, "avr_sim: the MCU %s at pc %#x; reset\n", st == cpu_Done ? "stopped" : "crashed", g_avr->pc);
                mcu_reset();
                break;
            }
        }
        if (!pump(master, &g_u0, 0)) break;
        if (bus_fd >= 0 && !pump(bus_fd, &g_u1, 1)) {
            fprintf(stderr, "avr_sim: the servo bus closed\n");
            break;
        }
        uart_feed(&g_u0, 0);
        uart_feed(&g_u1, g_dir_high);

        struct termios t;
        if (tcgetattr(slave, &t) == 0) {
            speed_t s = cfgetospeed(&t);
            if (s == B1200 && speed != B1200) {
                board_save(board);
                stats_print("reset (1200 baud touch)");
                mcu_reset();
                tcflush(slave, TCIOFLUSH);
                g_u0.rx.len = 0;
            }
            speed = s;
        }
        if (!app_seen && g_avr->pc < BOOT_BASE) {
            app_seen = 1;
            printf("app: running\n");
            fflush(stdout);
        }
        if (g_stats_asked) {
            g_stats_asked = 0;
            stats_print("stats");
        }

        sim_cycles += g_avr->cycle >= last_cycle ? g_avr->cycle - last_cycle : g_avr->cycle;
        last_cycle = g_avr->cycle;
        int64_t sim = (int64_t)(sim_cycles * 1000000000ULL / FREQ_HZ);
        if (clock_out) __atomic_store_n(clock_out, sim, __ATOMIC_RELEASE);
        /* Never ahead of the wall clock: a client that does not read the clock file runs on it. */
        int64_t wall = now_ns() - t0;
        if (sim > wall + 1000000) {
            struct pollfd p[2] = {{.fd = master, .events = POLLIN}, {.fd = bus_fd, .events = POLLIN}};
            int ms = (int)((sim - wall) / 1000000);
            poll(p, bus_fd >= 0 ? 2 : 1, ms);
        } else if (wall - sim > 100000000) {
            /* Slower than real time: do not try to catch up in a burst. */
            t0 += wall - sim - 100000000;
        }
        int64_t now = now_ns();
        if (now - last_save > SAVE_EVERY_NS) {
            board_save(board);
            last_save = now;
        }
    }
    board_save(board);
    stats_print("exit");
    stack_dump();
    return 0;
}
