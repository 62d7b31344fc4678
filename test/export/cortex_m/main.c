/* The exported policy on the Cortex-M4F (test/export/cortex_m.sh): pol_act on the rows of
 * inputs.h, each action printed as the bits of its four floats, then the cached form's check. */
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include "inputs.h"
#include "pol.h"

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
  printf("done %d\n", bad);
  return bad;
}
