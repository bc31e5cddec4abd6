/* The board under the node on QEMU's mps2-an386: the frame link's UART
 * (CMSDK APB UART0), a 1 ms SysTick, and the host through Arm
 * semihosting (the command line, a console, the exit code). Nothing here
 * knows the node; main_m4.c joins the two. */
#ifndef BIPED_PORT_MPS2_BOARD_H
#define BIPED_PORT_MPS2_BOARD_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* UART0 for the frame link, polled; SysTick at 1 kHz from the 25 MHz
 * system clock. */
void board_init(void);

/* The link's bytes. board_link_getc returns -1 when none is waiting. */
void board_link_write(const uint8_t *bytes, size_t n);
int board_link_getc(void);

/* Milliseconds since board_init (SysTick). */
uint32_t board_ms(void);

/* The system clock's ticks since board_init, from TIMER0 (25 MHz; wraps
 * after about 171 s, so take differences). Under QEMU's -icount shift=0
 * one tick is 40 instructions: the node's cost meter. */
#define BOARD_TICK_HZ 25000000u
uint32_t board_ticks(void);

/* The command line QEMU was given (-semihosting-config arg=...), split at
 * spaces into argv (argv[0] the program). Returns argc, 0 if the host
 * gave none. */
int board_cmdline(char *buf, size_t len, char **argv, int max_args);

/* A line to the host's console (semihosting SYS_WRITE0). */
void board_puts(const char *text);
/* Up to cap bytes of a host file through semihosting: the bytes read, or
 * -1 if it cannot be opened or read. */
int board_read_file(const char *path, uint8_t *buf, size_t cap);

/* Ends the emulation with this exit code (semihosting SYS_EXIT_EXTENDED). */
void board_exit(int code) __attribute__((noreturn));

#ifdef __cplusplus
}
#endif

#endif /* BIPED_PORT_MPS2_BOARD_H */
