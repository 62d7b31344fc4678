/* The exported policy on the Cortex-M4F (test/export/cortex_m.sh): pol_act on the rows of
 * inputs.h, each action printed as the bits of its four floats, then the cached form's check.
 * On the target (CORTEX_M defined) it also counts instructions with SysTick under QEMU's
 * -icount shift=0, where one instruction takes one virtual nanosecond: ticks are calibrated on a
 * loop of a known instruction count, then pol_act's are read over every row. */
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include "inputs.h"
#include "pol.h"

#ifdef CORTEX_M
#define SYST_CSR (*(volatile uint32_t*)0xE000E010u)
#define SYST_RVR (*(volatile uint32_t*)0xE000E014u)
#define SYST_CVR (*(volatile uint32_t*)0xE000E018u)
/* n iterations of subs + bne: 2 n instructions (plus a few) */
static void spin(uint32_t n) {
  __asm volatile("1: subs %0, %0, #1\n bne 1b" : "+r"(n)::"cc");
}
static uint32_t ticks(void (*f)(void)) {
  uint32_t a, b;
  SYST_RVR = 0xFFFFFFu;
  SYST_CVR = 0;
  SYST_CSR = 5u; /* enabled, processor clock */
  a = SYST_CVR;
  f();
  b = SYST_CVR;
  SYST_CSR = 0;
  return (a - b) & 0xFFFFFFu;
}
static void calibrate(void) { spin(500000u); }
static void all_rows(void) {
  float action[POL_ACT_DIM];
  int r;
  for (r = 0; r < N_ROWS; ++r) (void)pol_act(INPUTS[r], INPUTS[r] + POL_OBS_DIM, action);
}
#endif

int main(void) {
  float action[POL_ACT_DIM], cached[POL_ACT_DIM];
  pol_cache cache = {0};
  int r, i, bad = 0;
  for (r = 0; r < N_ROWS; ++r) {
    if (pol_act(INPUTS[r], INPUTS[r] + POL_OBS_DIM, action) != 0) ++bad;
    if (pol_act_cached(&cache, INPUTS[r], INPUTS[r] + POL_OBS_DIM, cached) != 0) ++bad;
    for (i = 0; i < POL_ACT_DIM; ++i) {
      uint32_t bits;
      memcpy(&bits, &action[i], sizeof bits);
      printf("%08lx%c", (unsigned long)bits, i + 1 < POL_ACT_DIM ? ' ' : '\n');
      if (action[i] != cached[i]) ++bad;
    }
  }
#ifdef CORTEX_M
  {
    const uint32_t cal = ticks(calibrate), run = ticks(all_rows);
    printf("instructions per call %lu (SysTick: %lu ticks for 1000000 instructions)\n",
           (unsigned long)((double)run * 1000000.0 / cal / N_ROWS), (unsigned long)cal);
  }
#endif
  printf("done %d\n", bad);
  return bad;
}
