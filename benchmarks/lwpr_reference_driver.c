/* Times the reference LWPR library (Klanke, Vijayakumar & Schaal) on a stream written by
 * benchmarks/lwpr_bench.py --reference: the same samples, in the same order, with the same
 * parameters as this project's cross 2D benchmark. Only this driver is ours; the library is built
 * outside the project from its public sources (docs/lwpr.md "Speed" has the commands).
 *
 * usage: lwpr_reference_driver STREAM REPEATS
 * STREAM: raw float64, n then n rows of (x0, x1, y). Prints one line per repeat:
 * "<seconds for the n sequential updates> <RFs> <seconds for 41 x 41 grid predictions>". */
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include "lwpr.h"

static double now(void) {
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return t.tv_sec + 1e-9 * t.tv_nsec;
}

int main(int argc, char **argv) {
    if (argc != 3) {
        fprintf(stderr, "usage: %s STREAM REPEATS\n", argv[0]);
        return 2;
    }
    FILE *f = fopen(argv[1], "rb");
    double nd;
    if (!f || fread(&nd, sizeof nd, 1, f) != 1) return 1;
    int n = (int)nd, repeats = atoi(argv[2]);
    double *s = malloc(sizeof(double) * 3 * n);
    if (fread(s, sizeof(double), 3 * n, f) != (size_t)(3 * n)) return 1;
    fclose(f);
    for (int rep = 0; rep < repeats; rep++) {
        LWPR_Model model;
        lwpr_init_model(&model, 2, 1, NULL);
        lwpr_set_init_D_spherical(&model, 50.0);
        lwpr_set_init_alpha(&model, 250.0);
        model.w_gen = 0.2;
        double t0 = now();
        for (int i = 0; i < n; i++) lwpr_update(&model, s + 3 * i, s + 3 * i + 2, NULL, NULL);
        double t_upd = now() - t0;
        double x[2], y, acc = 0.0;
        t0 = now();
        for (int a = 0; a < 41; a++)
            for (int b = 0; b < 41; b++) {
                x[0] = -1.0 + 0.05 * a;
                x[1] = -1.0 + 0.05 * b;
                lwpr_predict(&model, x, 0.001, &y, NULL, NULL);
                acc += y;
            }
        double t_pred = now() - t0;
        printf("%.9f %d %.9f %g\n", t_upd, model.sub[0].numRFS, t_pred, acc);
        lwpr_free_model(&model);
    }
    free(s);
    return 0;
}
