/* Bare-metal start of the Cortex-M4F test image (test/export/cortex_m.sh): the vector table, then
 * the reset handler enables the FPU (CP10/CP11 full access in CPACR), copies .data from flash,
 * clears .bss, opens semihosting's standard streams (newlib's rdimon) and runs main; its return
 * value leaves QEMU through semihosting's exit. */
#include <stdint.h>
#include <stdlib.h>

extern uint32_t _data_load, _data_start, _data_end, _bss_start, _bss_end, _stack_top;
extern int main(void);
extern void initialise_monitor_handles(void);

void reset_handler(void);
/* newlib's exit runs __libc_fini_array, which calls these (crti/crtn, left out by -nostartfiles) */
void _init(void);
void _fini(void);
void _init(void) {}
void _fini(void) {}
static void fault_handler(void) {
  exit(99);
}

__attribute__((section(".vectors"), used)) static void (*const vectors[16])(void) = {
    (void (*)(void))(&_stack_top), reset_handler, fault_handler, fault_handler, fault_handler,
    fault_handler, fault_handler, 0, 0, 0, 0, fault_handler, fault_handler, 0, fault_handler,
    fault_handler};

void reset_handler(void) {
  volatile uint32_t* cpacr = (volatile uint32_t*)0xE000ED88u;
  *cpacr |= (0xFu << 20);
  __asm volatile("dsb\n isb");
  for (uint32_t *s = &_data_load, *d = &_data_start; d < &_data_end;) *d++ = *s++;
  for (uint32_t* d = &_bss_start; d < &_bss_end;) *d++ = 0;
  initialise_monitor_handles();
  exit(main());
}
