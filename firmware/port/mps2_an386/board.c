#include "board.h"

#include <string.h>

/* CMSDK APB UART0 (ARM DDI 0479, the AN386 memory map). */
#define UART0_BASE 0x40004000u
#define UART_DATA (*(volatile uint32_t *)(UART0_BASE + 0x00u))
#define UART_STATE (*(volatile uint32_t *)(UART0_BASE + 0x04u))
#define UART_CTRL (*(volatile uint32_t *)(UART0_BASE + 0x08u))
#define UART_BAUDDIV (*(volatile uint32_t *)(UART0_BASE + 0x10u))
#define UART_STATE_TX_FULL 0x1u
#define UART_STATE_RX_FULL 0x2u
#define UART_CTRL_TX_EN 0x1u
#define UART_CTRL_RX_EN 0x2u

/* SysTick (ARMv7-M). */
#define SYST_CSR (*(volatile uint32_t *)0xE000E010u)
#define SYST_RVR (*(volatile uint32_t *)0xE000E014u)
#define SYST_CVR (*(volatile uint32_t *)0xE000E018u)

/* CMSDK APB TIMER0, clocked by the 25 MHz system clock as well. */
#define TIMER0_BASE 0x40000000u
#define TIMER0_CTRL (*(volatile uint32_t *)(TIMER0_BASE + 0x00u))
#define TIMER0_VALUE (*(volatile uint32_t *)(TIMER0_BASE + 0x04u))
#define TIMER0_RELOAD (*(volatile uint32_t *)(TIMER0_BASE + 0x08u))
#define TIMER_CTRL_EN 0x1u
#define TICKS_PER_MS (BOARD_TICK_HZ / 1000u)

/* Arm semihosting operations. */
#define SYS_OPEN 0x01u
#define SYS_CLOSE 0x02u
#define SYS_WRITE0 0x04u
#define SYS_READ 0x06u
#define SYS_GET_CMDLINE 0x15u
#define SYS_EXIT_EXTENDED 0x20u
#define ADP_STOPPED_APPLICATION_EXIT 0x20026u

static volatile uint32_t g_ms;

void SysTick_Handler(void)
{
    ++g_ms;
}

void board_init(void)
{
    /* QEMU's UART needs a divider of at least 16 to send; the emulated
     * line has no baud rate beyond that. */
    UART_BAUDDIV = 16u;
    UART_CTRL = UART_CTRL_TX_EN | UART_CTRL_RX_EN;
    SYST_RVR = TICKS_PER_MS - 1u;
    SYST_CVR = 0u;
    SYST_CSR = 0x7u;      /* processor clock, interrupt, enable */
    TIMER0_RELOAD = 0xFFFFFFFFu;
    TIMER0_VALUE = 0xFFFFFFFFu;
    TIMER0_CTRL = TIMER_CTRL_EN;
}

void board_link_write(const uint8_t *bytes, size_t n)
{
    for (size_t i = 0; i < n; ++i) {
        while (UART_STATE & UART_STATE_TX_FULL) {
        }
        UART_DATA = bytes[i];
    }
}

int board_link_getc(void)
{
    if (!(UART_STATE & UART_STATE_RX_FULL)) {
        return -1;
    }
    return (int)(UART_DATA & 0xFFu);
}

uint32_t board_ms(void)
{
    return g_ms;
}

/* A free-running down-counter, read in one access: no interrupt to race,
 * unlike SysTick's millisecond count and its counter. */
uint32_t board_ticks(void)
{
    return 0xFFFFFFFFu - TIMER0_VALUE;
}

static uint32_t semihost(uint32_t op, const void *arg)
{
    register uint32_t r0 __asm__("r0") = op;
    register const void *r1 __asm__("r1") = arg;
    __asm__ volatile("bkpt 0xAB" : "+r"(r0) : "r"(r1) : "memory");
    return r0;
}

int board_cmdline(char *buf, size_t len, char **argv, int max_args)
{
    struct {
        char *buf;
        uint32_t len;
    } block = { buf, (uint32_t)len };
    if (len == 0 || semihost(SYS_GET_CMDLINE, &block) != 0) {
        return 0;
    }
    buf[block.len < len ? block.len : len - 1u] = '\0';
    int argc = 0;
    char *p = buf;
    while (*p && argc < max_args - 1) {
        while (*p == ' ') {
            *p++ = '\0';
        }
        if (!*p) {
            break;
        }
        argv[argc++] = p;
        while (*p && *p != ' ') {
            ++p;
        }
    }
    argv[argc] = 0;
    return argc;
}

int board_read_file(const char *path, uint8_t *buf, size_t cap)
{
    /* Mode 0 is "r"; the name's length excludes its NUL. */
    const uint32_t open_block[3] = { (uint32_t)(uintptr_t)path, 0u, (uint32_t)strlen(path) };
    const uint32_t handle = semihost(SYS_OPEN, open_block);
    if (handle == 0xFFFFFFFFu) {
        return -1;
    }
    const uint32_t read_block[3] = { handle, (uint32_t)(uintptr_t)buf, (uint32_t)cap };
    /* SYS_READ answers the bytes it did not read. */
    const uint32_t not_read = semihost(SYS_READ, read_block);
    const uint32_t close_block[1] = { handle };
    (void)semihost(SYS_CLOSE, close_block);
    return not_read > cap ? -1 : (int)(cap - not_read);
}

void board_puts(const char *text)
{
    (void)semihost(SYS_WRITE0, text);
}

void board_exit(int code)
{
    const uint32_t block[2] = { ADP_STOPPED_APPLICATION_EXIT, (uint32_t)code };
    (void)semihost(SYS_EXIT_EXTENDED, block);
    for (;;) {
    }
}
