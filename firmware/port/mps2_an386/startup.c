/* Reset and the faults: the vector table, .data and .bss, the FPU, then
 * main. A fault names itself and its registers on the host's console and
 * ends the emulation with exit code 70: a node that faulted must not
 * look like one that ran to its end. */
#include <stdint.h>

#include "board.h"

extern uint32_t _data_start, _data_end, _data_load, _bss_start, _bss_end, _stack_top;
extern int main(void);
void Reset_Handler(void);
void SysTick_Handler(void);

#define EXIT_FAULT 70

#define SCB_CPACR (*(volatile uint32_t *)0xE000ED88u)
#define SCB_CFSR (*(volatile uint32_t *)0xE000ED28u)
#define SCB_HFSR (*(volatile uint32_t *)0xE000ED2Cu)
#define SCB_MMFAR (*(volatile uint32_t *)0xE000ED34u)
#define SCB_BFAR (*(volatile uint32_t *)0xE000ED38u)

static void put_hex(char *out, uint32_t v)
{
    static const char digits[] = "0123456789abcdef";
    for (int i = 0; i < 8; ++i) {
        out[i] = digits[(v >> (28 - 4 * i)) & 0xFu];
    }
}

/* The stacked frame of the faulting code: r0-r3, r12, lr, pc, xpsr. */
static void report_fault(const char *name, const uint32_t *frame)
{
    char line[] = "biped-fw (m4): ............ fault: pc=........ lr=........ cfsr=........ hfsr=........ "
                  "bfar=........\n";
    int at = 15;
    for (const char *c = name; *c && at < 27; ++c) {
        line[at++] = *c;
    }
    put_hex(&line[38], frame[6]);
    put_hex(&line[50], frame[5]);
    put_hex(&line[64], SCB_CFSR);
    put_hex(&line[78], SCB_HFSR);
    put_hex(&line[92], SCB_BFAR);
    board_puts(line);
    board_exit(EXIT_FAULT);
}

/* Naked: the stacked frame is wherever the faulting code's stack pointer
 * was (EXC_RETURN bit 2: main or process stack). */
#define FAULT_HANDLER(fn, label)                                                  \
    void fn(void) __attribute__((naked));                                         \
    void fn(void)                                                                 \
    {                                                                             \
        __asm__ volatile("tst lr, #4\n"                                          \
                         "ite eq\n"                                              \
                         "mrseq r1, msp\n"                                       \
                         "mrsne r1, psp\n"                                       \
                         "ldr r0, =" #label "\n"                                 \
                         "b fault_entry\n");                                     \
    }

void fault_entry(const char *name, const uint32_t *frame) __attribute__((used, noreturn));
void fault_entry(const char *name, const uint32_t *frame)
{
    report_fault(name, frame);
    for (;;) {
    }
}

__attribute__((used)) static const char k_hard[] = "hard";
__attribute__((used)) static const char k_mem[] = "memmanage";
__attribute__((used)) static const char k_bus[] = "bus";
__attribute__((used)) static const char k_usage[] = "usage";
FAULT_HANDLER(HardFault_Handler, k_hard)
FAULT_HANDLER(MemManage_Handler, k_mem)
FAULT_HANDLER(BusFault_Handler, k_bus)
FAULT_HANDLER(UsageFault_Handler, k_usage)

static void unexpected(void)
{
    board_puts("biped-fw (m4): unexpected interrupt\n");
    board_exit(EXIT_FAULT);
}

void Reset_Handler(void)
{
    /* The FPU first: the C below may already use it. CP10 and CP11, full
     * access. */
    SCB_CPACR |= 0xFu << 20;
    __asm__ volatile("dsb\n isb" ::: "memory");
    uint32_t *src = &_data_load;
    for (uint32_t *dst = &_data_start; dst < &_data_end;) {
        *dst++ = *src++;
    }
    for (uint32_t *dst = &_bss_start; dst < &_bss_end;) {
        *dst++ = 0u;
    }
    /* The configurable faults report as themselves rather than as a hard
     * fault. */
    *(volatile uint32_t *)0xE000ED24u |= (1u << 16) | (1u << 17) | (1u << 18);
    board_exit(main());
}

typedef void (*vector_t)(void);
__attribute__((section(".isr_vector"), used)) static const vector_t k_vectors[16 + 32] = {
    (vector_t)(uintptr_t)&_stack_top,
    Reset_Handler,
    unexpected,            /* NMI */
    HardFault_Handler,
    MemManage_Handler,
    BusFault_Handler,
    UsageFault_Handler,
    0, 0, 0, 0,
    unexpected,            /* SVCall */
    unexpected,            /* DebugMon */
    0,
    unexpected,            /* PendSV */
    SysTick_Handler,
    [16 ... 16 + 31] = unexpected,
};
