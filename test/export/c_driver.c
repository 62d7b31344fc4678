/* Test driver of the C export (test/export/c_export.sh): reads rows of obs[OBS] then lam[LAM]
 * (float32) from stdin, writes pol_act's action[ACT] for each to stdout, and checks that
 * pol_act_cached gives the same bits and that a non-finite input is refused with -1 and zeros. */
#include <math.h>
#include <stdio.h>

#include "pol.h"

int main(void) {
  float obs[POL_OBS_DIM], lam[POL_LAM_DIM], a[POL_ACT_DIM], b[POL_ACT_DIM];
  pol_cache cache = {0};
  long rows = 0, bad = 0;
  int i;
  while (fread(obs, sizeof obs, 1, stdin) == 1 && fread(lam, sizeof lam, 1, stdin) == 1) {
    ++rows;
    if (pol_act(obs, lam, a) != 0) ++bad;
    if (pol_act_cached(&cache, obs, lam, b) != 0) ++bad;
    for (i = 0; i < POL_ACT_DIM; ++i)
      if (a[i] != b[i]) ++bad;
    if (fwrite(a, sizeof a, 1, stdout) != 1) return 3;
  }
  obs[0] = NAN;
  if (pol_act(obs, lam, a) != -1) ++bad;
  for (i = 0; i < POL_ACT_DIM; ++i)
    if (a[i] != 0.0f) ++bad;
  fprintf(stderr, "c_driver: %ld rows, %ld problems\n", rows, bad);
  return bad ? 1 : 0;
}
