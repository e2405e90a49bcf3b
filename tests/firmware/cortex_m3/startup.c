/* Bare-metal start-up for running the C wave core's test harness on an emulated Cortex-M3
 * (qemu-system-arm -M lm3s6965evb -semihosting; tests/firmware/test_cortex_m3.py).
 *
 * The vector table, .data/.bss set-up, and argv from the semihosting command line
 * (SYS_GET_CMDLINE), so the same harness.c runs on the host and on the emulated board.
 * stdout and exit() go through newlib's semihosting syscalls (librdimon). A fault ends
 * QEMU with status 3 instead of hanging. */
#include <stdint.h>
#include <stdlib.h>

extern uint32_t _sidata, _sdata, _edata, _sbss, _ebss, _estack;
extern int main(int argc, char **argv);
extern void initialise_monitor_handles(void);

void Reset_Handler(void);
void Fault_Handler(void);

static uint32_t semihost(uint32_t op, void *arg)
{
    register uint32_t r0 __asm__("r0") = op;
    register void *r1 __asm__("r1") = arg;
    __asm__ volatile("bkpt 0xAB" : "+r"(r0) : "r"(r1) : "memory");
    return r0;
}

#define SYS_GET_CMDLINE 0x15u
#define SYS_EXIT 0x18u
#define ADP_STOPPED_RUNTIME_ERROR_UNKNOWN 0x20023u
#define MAX_ARGS 16

static char cmdline[256];
static char *args[MAX_ARGS + 1];

void Fault_Handler(void)
{
    semihost(SYS_EXIT, (void *)ADP_STOPPED_RUNTIME_ERROR_UNKNOWN);
    for (;;) {
    }
}

/* Initial stack pointer, then the reset, NMI and fault handlers (addresses, as the core reads them). */
__attribute__((section(".vectors"), used)) const uintptr_t vector_table[] = {
    (uintptr_t)&_estack,       (uintptr_t)Reset_Handler, (uintptr_t)Fault_Handler, (uintptr_t)Fault_Handler,
    (uintptr_t)Fault_Handler, (uintptr_t)Fault_Handler,  (uintptr_t)Fault_Handler,
};

static int split_cmdline(void)
{
    struct {
        char *buf;
        uint32_t len;
    } block = {cmdline, sizeof cmdline - 1};
    int argc = 0;
    char *p = cmdline;
    if (semihost(SYS_GET_CMDLINE, &block) != 0) {
        return 0;
    }
    cmdline[block.len] = '\0';
    while (*p && argc < MAX_ARGS) {
        while (*p == ' ') {
            *p++ = '\0';
        }
        if (!*p) {
            break;
        }
        args[argc++] = p;
        while (*p && *p != ' ') {
            p++;
        }
    }
    args[argc] = 0;
    return argc;
}

/* newlib's exit() runs the fini array and calls _fini (crti.o's job, left out with the
 * start files): C has nothing to run there. */
void _init(void);
void _fini(void);
void _init(void) {}
void _fini(void) {}

void Reset_Handler(void)
{
    uint32_t *src = &_sidata, *dst = &_sdata;
    int argc;
    while (dst < &_edata) {
        *dst++ = *src++;
    }
    for (dst = &_sbss; dst < &_ebss; dst++) {
        *dst = 0;
    }
    initialise_monitor_handles();
    argc = split_cmdline();
    exit(main(argc, args));
}
